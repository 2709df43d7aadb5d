"""What the solid EOS kinds share."""

#: Solids: c^2 >= SOUND_SPEED2_FLOOR * c0^2. Tension can drive the thermodynamic c^2 negative
#: (the state is mechanically unstable; a real solid spalls), so c >= c0/10; a non-positive
#: density returns that floor.
SOUND_SPEED2_FLOOR = 1.0e-2
