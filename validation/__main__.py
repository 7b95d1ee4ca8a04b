import sys

from needlebath.validation.cli import main

sys.exit(main())
