from aerialswing.cli import main

raise SystemExit(main())
