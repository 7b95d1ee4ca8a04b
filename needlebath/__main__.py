"""``python -m needlebath``: the command line (:mod:`needlebath.cli`)."""

import sys

from needlebath.cli import main

sys.exit(main())
