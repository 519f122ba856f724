import sys

from wmr_gym.commands.main import main

sys.exit(main())
