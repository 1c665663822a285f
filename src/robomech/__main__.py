from robomech.cli import main

raise SystemExit(main())
