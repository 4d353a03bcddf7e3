from pathlib import Path

from garment_perception.bench.hanging import run_hanging_benchmark

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "sim" / "hanging"


def test_the_strategy_reads_the_simulated_steps_like_the_simulator():
    r = run_hanging_benchmark([FIXTURES])
    assert r["n_samples"] == 2
    for run in r["strategy"]:
        # the camera's view of each step: lowest point within 2 cm of the lowest vertex,
        # hanging length within 2 cm of the simulator's, and the same decisions
        assert run["agrees"], run
        assert max(run["lowest_point_error_m"]) < 0.02
        assert all(abs(a - b) < 0.02 for a, b in zip(run["length_measured"],
                                                      run["length_true"], strict=False))
    assert r["strategy_agreement"] == 1.0
    assert set(r["per_class_recall"]) == {"tshirt", "shorts"}
