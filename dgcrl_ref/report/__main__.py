"""``python -m dgcrl_ref.report``: the same command as ``python -m dgcrl_ref report``."""
import sys

from dgcrl_ref.report import main

sys.exit(main())
