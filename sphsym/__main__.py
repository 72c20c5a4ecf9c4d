from sphsym.apps.cli import main

raise SystemExit(main())
