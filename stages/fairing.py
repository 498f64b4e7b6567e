"""Pipeline stage fairing (see srcurvann.pipeline.STAGES)."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("fairing", argv)


if __name__ == "__main__":
    raise SystemExit(main())
