"""`python -m leggedrl.view`: the entry point of leggedrl/tools/view.py."""

from leggedrl.tools.view import main

if __name__ == "__main__":
    main()
