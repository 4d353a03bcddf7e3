"""The package, its CLI and the engine-free parts of `sim` work with the extra absent."""

import subprocess
import sys
import textwrap

BLOCK = textwrap.dedent("""
    import sys
    class NoEngine:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("newton", "warp"):
                raise ModuleNotFoundError(f"No module named {name!r}")
            return None
    sys.meta_path.insert(0, NoEngine())
""")


def run(code):
    return subprocess.run([sys.executable, "-c", BLOCK + textwrap.dedent(code)],
                          capture_output=True, text=True, timeout=300)


def test_package_imports_and_renders_without_the_engine():
    out = run("""
        import garment_perception, garment_perception.cli.main
        from garment_perception.sim import rectangle_mesh, render
        from garment_perception.sim.sample import write_sample
        from garment_perception.sim.dataset import generate_dataset
        v, t, uv = rectangle_mesh(0.2, 0.2, nx=2, ny=2); v[:, 2] = 1.0
        r = render(v, t, [[500, 0, 20], [0, 500, 20], [0, 0, 1]], width=40, height=40)
        print("ok", int(r.mask.sum()) > 0)
    """)
    assert out.returncode == 0, out.stderr
    assert "ok True" in out.stdout


def test_simulating_without_the_engine_says_how_to_install_it():
    out = run("""
        import sys
        from garment_perception.cli.main import app
        sys.argv = ["garment", "simulate", "towel", "--out", "unused"]
        app()
    """)
    assert out.returncode == 1
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "garment-perception[sim]" in lines[0], out.stderr


def test_layered_towels_need_no_engine(tmp_path):
    out = run(f"""
        import sys
        from garment_perception.cli.main import app
        sys.argv = ["garment", "simulate", "dataset", "--kind", "towel-layered", "--n", "2",
                    "--out", {str(tmp_path)!r}]
        app()
    """)
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0000", "0001"]
