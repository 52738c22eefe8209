import sys

from grasplens.cli import main

sys.exit(main())
