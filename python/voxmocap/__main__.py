import sys

from voxmocap.cli import main

sys.exit(main())
