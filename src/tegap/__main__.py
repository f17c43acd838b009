from tegap.cli import main

raise SystemExit(main())
