from sphlab.cli import main; import sys; sys.exit(main())
