"""``python -m pcpg_sim.replay``: the same options as ``pcpg replay``."""

import warnings

from .cli import main

if __name__ == "__main__":
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    raise SystemExit(main())
