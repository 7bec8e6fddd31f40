"""``python -m mrabs_ctrl.cli``."""

import sys

from . import main

sys.exit(main())
