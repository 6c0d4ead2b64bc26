"""``python -m otbench``."""

import sys

from .cli import main

sys.exit(main())
