"""``python -m grasplens.cli``: the same as the ``grasplens`` console script."""

import sys

from grasplens.cli import main

sys.exit(main())
