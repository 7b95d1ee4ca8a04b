"""``python -m needlebath``: the command line."""

import sys

from needlebath.validation.cli import main

sys.exit(main())
