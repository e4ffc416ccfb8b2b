"""Built-in skill plugins of adl-exec (registered through the ``adl_exec.skills`` entry points)."""

from skills.sim.quiet import quiet_c_output

with quiet_c_output():   # pybullet prints its build time on import, straight to fd 1
    try:
        import pybullet  # noqa: F401
    except ImportError:   # perception and the interfaces work without it (a real robot)
        pass
