"""The material registries: every EOS kind and every strength kind, one module each.

To add a kind, write its module (a ``KIND`` and its @njit functions, see kinds.py and any
module here), list it below, and add its code to the dispatch in physics/eos.py (an EOS)
or physics/plasticity.py (a strength model). The codes, the deck schema's variants (so
`gsph keys` and the README table), the material table's rows and the deck's material
rules all follow from the ``KIND``.
"""

from gsph_cli.materials import (elastic, ideal_gas, johnson_cook, mie_gruneisen, no_strength, stiffened_gas,
                                tillotson, von_mises)
from gsph_cli.materials.kinds import EosKind, StrengthKind

#: EOS kinds by deck name, in the order the deck reference lists them.
EOS_KINDS: dict[str, EosKind] = {k.name: k for k in (ideal_gas.KIND, mie_gruneisen.KIND, stiffened_gas.KIND,
                                                     tillotson.KIND)}
#: Strength kinds by name; "none" (no strength table) is not a deck kind.
STRENGTH_KINDS: dict[str, StrengthKind] = {k.name: k for k in (no_strength.KIND, elastic.KIND, von_mises.KIND,
                                                               johnson_cook.KIND)}

EOS_MODULES = {ideal_gas.CODE: ideal_gas, mie_gruneisen.CODE: mie_gruneisen, stiffened_gas.CODE: stiffened_gas,
               tillotson.CODE: tillotson}
STRENGTH_MODULES = {no_strength.CODE: no_strength, elastic.CODE: elastic, von_mises.CODE: von_mises,
                    johnson_cook.CODE: johnson_cook}

EOS_CODES = {name: k.code for name, k in EOS_KINDS.items()}
STRENGTH_CODES = {name: k.code for name, k in STRENGTH_KINDS.items()}

#: Width of the material table's EOS and strength parameter rows: the longest row.
N_EOS_PARAMETERS = max(len(k.row) for k in EOS_KINDS.values())
N_STRENGTH_PARAMETERS = max(len(k.row) for k in STRENGTH_KINDS.values())

#: Codes of the gases (for numpy tests; the jitted test is physics.eos.eos_is_gas).
GAS_CODES = tuple(k.code for k in EOS_KINDS.values() if k.gas)


def _unique(kinds, what):
    codes = [k.code for k in kinds.values()]
    if len(set(codes)) != len(codes):
        raise RuntimeError(f"two {what} kinds share a code: {codes}")


_unique(EOS_KINDS, "EOS")
_unique(STRENGTH_KINDS, "strength")


def is_gas(eos_kind: str) -> bool:
    """Is a material of this EOS kind a gas (no tension, no strength, e >= 0)?"""
    return EOS_KINDS[eos_kind].gas


def supports(eos_kind: str, riemann: str) -> bool:
    """Can the scheme.riemann solver `riemann` take a material of this EOS kind?"""
    return riemann in EOS_KINDS[eos_kind].riemann


def deck_strength_kinds() -> dict:
    """{name: section} of the strength kinds a deck may name."""
    return {name: k.section for name, k in STRENGTH_KINDS.items() if k.section is not None}


def material_rows(material: dict) -> tuple[int, list[float], int, list[float], float]:
    """(eos code, eos row, strength code, strength row, shear modulus) of a resolved material."""
    eos = EOS_KINDS[material["eos"]["kind"]]
    spec = {**material["eos"], "density": material.get("density")}
    strength = material.get("strength")
    kind = STRENGTH_KINDS["none" if strength is None else strength["kind"]]
    return (eos.code, [spec[key] for key in eos.row], kind.code,
            [strength[key] for key in kind.row] if strength else [],
            strength["shear_modulus"] if strength else 0.0)


def material_rules(material: dict) -> list[tuple[tuple, str]]:
    """[(key path inside the material, complaint)] of the kinds' own rules."""
    out = []
    spec = {**material["eos"], "density": material.get("density")}
    out += [(("eos", key), msg) for key, msg in EOS_KINDS[material["eos"]["kind"]].rules(spec)]
    strength = material.get("strength")
    if strength is not None:
        out += [(("strength", key), msg) for key, msg in STRENGTH_KINDS[strength["kind"]].rules(strength)]
    return out
