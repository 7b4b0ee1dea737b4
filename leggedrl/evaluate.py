"""`python -m leggedrl.evaluate`: the entry point of leggedrl/tools/evaluate.py."""

from leggedrl.tools.evaluate import main

if __name__ == "__main__":
    main()
