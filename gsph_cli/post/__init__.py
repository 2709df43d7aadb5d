"""After a run: pictures (gsph plot) and ParaView states (gsph view) of its output folder."""
