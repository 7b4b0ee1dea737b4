"""`python -m leggedrl.export`: the entry point of leggedrl/tools/export.py."""

from leggedrl.tools.export import main

if __name__ == "__main__":
    main()
