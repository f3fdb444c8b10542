import sys

from nesyctl.cli import main

sys.exit(main())
