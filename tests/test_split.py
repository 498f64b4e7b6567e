from srcurvann.dataset.split import assign_splits


def test_split_by_model_counts_and_disjoint():
    names = [f"model{i:03d}" for i in range(100)]
    s = assign_splits(names, test_fraction=0.15, val_fraction=0.1, seed=0)
    groups = {k: {n for n, v in s.items() if v == k} for k in ("train", "val", "test")}
    assert len(groups["test"]) == 15 and len(groups["val"]) == 9 and len(groups["train"]) == 76
    assert not (groups["test"] & groups["train"]) and not (groups["val"] & groups["train"])
    assert set(s) == set(names)


def test_split_deterministic_and_order_free():
    names = [f"m{i}" for i in range(30)]
    a = assign_splits(names, test_fraction=0.2, val_fraction=0.1, seed=4)
    b = assign_splits(list(reversed(names)), test_fraction=0.2, val_fraction=0.1, seed=4)
    assert a == b
    c = assign_splits(names, test_fraction=0.2, val_fraction=0.1, seed=5)
    assert a != c


def test_adding_a_model_moves_few():
    names = [f"m{i}" for i in range(200)]
    a = assign_splits(names, test_fraction=0.15, val_fraction=0.1, seed=0)
    b = assign_splits(names + ["new"], test_fraction=0.15, val_fraction=0.1, seed=0)
    moved = sum(a[n] != b[n] for n in names)
    assert moved <= 3


def test_small_sets_still_get_a_test_model():
    s = assign_splits(["a", "b", "c"], test_fraction=0.15, val_fraction=0.1, seed=0)
    assert sorted(s.values()).count("test") == 1
    assert assign_splits(["a", "b"], test_fraction=1.0, val_fraction=0.1, seed=0) == {"a": "test", "b": "test"}
