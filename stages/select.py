"""Keep closed, manifold, one-component meshes from data.source; normalize; split."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("select", argv)


if __name__ == "__main__":
    raise SystemExit(main())
