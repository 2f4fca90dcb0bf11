"""Device layer: firmware and the host side of the parameter protocol.

`sim` must not import from here: data flows sim → device → app.
"""
