"""`python -m leggedrl.studies`: the entry point of leggedrl/tools/studies.py."""

from leggedrl.tools.studies import main

if __name__ == "__main__":
    main()
