import sys

from ecompass.cli import main

sys.exit(main())
