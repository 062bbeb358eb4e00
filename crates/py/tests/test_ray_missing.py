"""Without Ray installed, `import impadm.ray` works and its functions say what to install."""

import subprocess
import sys


def test_a_missing_ray_is_a_clear_import_error():
    code = (
        "import sys; sys.modules['ray'] = None\n"  # as if Ray were not installed
        "import impadm, impadm.ray\n"
        "try:\n"
        "    impadm.ray.sweep('scenarios/sweep_mass_steps.toml', ['seed=1,2'])\n"
        "except ImportError as e:\n"
        "    print(e)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "impadm.ray needs Ray: pip install 'ray==2.61.0'" in r.stdout
