"""Device layer: firmware and the host side of the parameter protocol.

Empty until the device issue (#3) lands; `sim` must not import from here.
"""
