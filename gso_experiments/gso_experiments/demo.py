"""`make demo`: the default scenario through the node stack (not built yet)."""
import sys


def main() -> int:
    print("make demo: the default scenario (SPHERICAL with distal teaching) needs the "
          "bridge and controller nodes, which are not built yet (see README, Status).",
          file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
