"""OCS Bench application layer: the `ocsbench` command line (and, with the
dashboard issue, the web backend). Depends on `sim`; nothing depends on it."""
