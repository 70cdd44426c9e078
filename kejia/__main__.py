from kejia.cli import main

raise SystemExit(main())
