"""Pipeline stage cv_repair (see srcurvann.pipeline.STAGES)."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("cv_repair", argv)


if __name__ == "__main__":
    raise SystemExit(main())
