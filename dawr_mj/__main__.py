import sys

from dawr_mj.cli import main

sys.exit(main())
