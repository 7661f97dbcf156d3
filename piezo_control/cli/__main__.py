"""`python -m piezo_control.cli ...`: the same as `piezo ...`."""

import sys

from piezo_control.cli.main import main

sys.exit(main())
