from psdtrace.cli import main

raise SystemExit(main())
