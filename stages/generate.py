"""Write the procedural default data set (data.synthetic)."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("generate", argv)


if __name__ == "__main__":
    raise SystemExit(main())
