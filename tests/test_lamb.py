"""The exact 2D Lamb problem (continuum/lamb.py) against independent values, and the
lamb_line_load case against it (docs/verification.md)."""
import numpy as np
import pytest

from continuum import lamb

E, NU, RHO = 20e9, 0.25, 2300.0          # the peer's material
CP, CS = lamb.wave_speeds(E, NU, RHO)
MU = E / (2 * (1 + NU))


# --- the Rayleigh root ------------------------------------------------------------------------

def test_rayleigh_speed_closed_form_at_quarter_poisson():
    # nu = 1/4 (lambda = mu): xi^2 = 2 - 2/sqrt(3) (Rayleigh 1885; Graff 1975, section 6.3)
    assert lamb.rayleigh_speed(CP, CS) / CS == pytest.approx(np.sqrt(2 - 2 / np.sqrt(3)), rel=1e-13)


@pytest.mark.parametrize("nu", [0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.49])
def test_rayleigh_speed_roots_the_rationalised_equation_and_viktorov(nu):
    cp, cs = lamb.wave_speeds(1e9, nu, 1000.0)
    xi2, k2 = (lamb.rayleigh_speed(cp, cs) / cs) ** 2, (cs / cp) ** 2
    # the rationalised (cubic in xi^2) Rayleigh equation, scaled by its constant term
    assert (xi2 ** 3 - 8 * xi2 ** 2 + (24 - 16 * k2) * xi2 - 16 * (1 - k2)) / (16 * (1 - k2)) == pytest.approx(0, abs=1e-13)
    # Viktorov (1967): c_R / c_s ~ (0.87 + 1.12 nu) / (1 + nu), within 0.5 %
    assert np.sqrt(xi2) == pytest.approx((0.87 + 1.12 * nu) / (1 + nu), rel=5e-3)


def test_rayleigh_pole_amplitude_ratio_is_the_rayleigh_ellipticity():
    # the pole's delta in u_x and principal value in u_z are a Hilbert pair (H[delta] = 1/(pi t)):
    # |u_x / u_z| of the Rayleigh pulse is the Rayleigh wave's ellipticity 2 sqrt(1 - xi^2) / (2 - xi^2)
    # (Achenbach 1973, section 5.11), 0.6812 at nu = 1/4
    xi2 = 2 - 2 / np.sqrt(3)
    for x in (0.1, -0.7):
        t_r, c_x, c_z, d_x, d_z = lamb.rayleigh_pole(x, CP, CS, MU)
        assert c_x == 0 and d_z == 0
        assert abs(d_x) / (np.pi * abs(c_z)) == pytest.approx(2 * np.sqrt(1 - xi2) / (2 - xi2), rel=1e-12)
        assert t_r == pytest.approx(abs(x) / (CS * np.sqrt(xi2)), rel=1e-13)


# --- the step response: arrivals and the static (Flamant) limit ------------------------------

def test_step_response_arrivals():
    x = 0.2
    tp, ts, tr = x / CP, x / CS, x / lamb.rayleigh_speed(CP, CS)
    ux, uy = lamb.step_response(x, np.array([0.999 * tp, 1.001 * tp, 0.99 * ts, 1.001 * ts, 0.999 * tr,
                                             1.001 * tr]), E, NU, RHO)
    assert ux[0] == 0 and uy[0] == 0                       # nothing before the P arrival
    assert abs(ux[1]) > 0 and abs(uy[1]) > 0               # the P head has arrived
    # between the S and the Rayleigh arrivals the horizontal step response is constant (g_x = 0),
    # before the S arrival it is not: the S arrival
    ux_s = lamb.step_response(x, np.linspace(1.001 * ts, 0.999 * tr, 7), E, NU, RHO)[0]
    assert np.ptp(ux_s) < 1e-6 * lamb.flamant_surface(E, NU)[0]
    assert abs(ux[2] - ux[3]) > 1e-3 * lamb.flamant_surface(E, NU)[0]
    # the Rayleigh arrival: u_x jumps, u_y has a logarithmic spike upward on both sides
    assert abs(ux[5] - ux[4]) > 0.9 * lamb.flamant_surface(E, NU)[0]
    near = lamb.step_response(x, tr * (1 + np.array([1e-3, 1e-6])), E, NU, RHO)[1]
    assert near[1] > near[0] > 0
    # ... also just before it, where the principal value's integrand is nearly singular: the
    # quadrature agrees with itself at twice the points
    before = tr * (1 - np.array([1e-3, 1e-5, 1e-7]))
    u32, u64 = (lamb.step_response(x, before, E, NU, RHO, n=n)[1] for n in (32, 64))
    np.testing.assert_allclose(u32, u64, rtol=1e-9)
    assert np.all(np.diff(u32) > 0)                       # rising into the spike


@pytest.mark.parametrize("nu", [0.25, 0.33])
@pytest.mark.parametrize("x", [0.05, -0.3])
def test_step_response_reaches_flamant_horizontal_displacement(nu, x):
    # Johnson (1985) eq. 2.19a: u_x = -(1 - 2 nu)(1 + nu) P sign(x) / (2 E), towards the load,
    # reached exactly once the Rayleigh wave has passed
    cp, cs = lamb.wave_speeds(E, nu, RHO)
    t = np.array([1.01, 2.0, 10.0, 1000.0]) * abs(x) / lamb.rayleigh_speed(cp, cs)
    ux, _ = lamb.step_response(x, t, E, nu, RHO)
    np.testing.assert_allclose(ux, -(1 - 2 * nu) * (1 + nu) / (2 * E) * np.sign(x), rtol=1e-10)


def test_step_response_vertical_tends_to_flamant_logarithm():
    # Johnson (1985) eq. 2.19b: u_z(x1) - u_z(x2) = 2 (1 - nu^2) P ln(x2 / x1) / (pi E) (down);
    # the step response approaches it as the static field spreads (corrections ~ x / (c t))
    x1, x2 = 0.1, 0.25
    flamant = 2 * (1 - NU ** 2) / (np.pi * E) * np.log(x2 / x1)
    gaps = []
    for t in (1e2 * x2 / CS, 1e4 * x2 / CS):
        (_, u1), (_, u2) = (lamb.step_response(x, np.array([t]), E, NU, RHO) for x in (x1, x2))
        gaps.append(abs((u2 - u1)[0] / flamant - 1))          # y up: the nearer point is lower
        assert (u1 < u2)[0] and (u1 < 0)[0]
    assert gaps[1] < 1e-6 and gaps[1] < gaps[0] / 50


# --- the pulse response ------------------------------------------------------------------------

T_PULSE, F0 = 10e-6, 1e6


def test_pulse_velocity_symmetry_and_causality():
    x = 0.05
    tr = x / lamb.rayleigh_speed(CP, CS)
    t = np.linspace(0, tr + 2 * T_PULSE, 300)
    vx, vy = lamb.surface_velocity(x, t, F0, T_PULSE, E, NU, RHO)
    wx, wy = lamb.surface_velocity(-x, t, F0, T_PULSE, E, NU, RHO)
    np.testing.assert_allclose(wy, vy, rtol=0, atol=1e-12 * np.abs(vy).max())       # u_y even in x
    np.testing.assert_allclose(wx, -vx, rtol=0, atol=1e-12 * np.abs(vx).max())      # u_x odd
    assert np.all(vx[t <= x / CP] == 0) and np.all(vy[t <= x / CP] == 0)
    # the Rayleigh pulse dominates: the largest vertical velocity lies within the pulse's
    # duration after t_R; once it has passed, u_x stands still (its step response is constant
    # after t_R) while u_y creeps back (its step response grows like ln t)
    k = np.argmax(np.abs(vy))
    assert tr < t[k] < tr + T_PULSE
    after = t > tr + 1.01 * T_PULSE
    assert np.all(vx[after] == 0) and np.all(vy[after] > 0)


def test_velocity_is_the_derivative_of_displacement():
    x, h = 0.05, 1e-9
    t = np.linspace(x / CP, x / CS + 2 * T_PULSE, 40)
    u_plus, u_minus = (np.array(lamb.surface_displacement(x, t + s, F0, T_PULSE, E, NU, RHO)) for s in (h, -h))
    v = np.array(lamb.surface_velocity(x, t, F0, T_PULSE, E, NU, RHO))
    np.testing.assert_allclose((u_plus - u_minus) / (2 * h), v, rtol=0, atol=1e-6 * np.abs(v).max())


def test_convolution_converges_with_its_resolution():
    x = 0.05
    t = np.linspace(0, x / lamb.rayleigh_speed(CP, CS) + 2 * T_PULSE, 120)
    ref = np.array(lamb.surface_velocity(x, t, F0, T_PULSE, E, NU, RHO, n=64))
    err = [np.linalg.norm(np.array(lamb.surface_velocity(x, t, F0, T_PULSE, E, NU, RHO, n=n)) - ref)
           / np.linalg.norm(ref) for n in (8, 16, 24)]
    assert err[0] > 1e-4 and err[1] < err[0] / 1e3 and err[2] < err[1] / 100 and err[2] < 1e-9


# --- the case through the case format ----------------------------------------------------------

CASE = "cases/lamb_line_load"


def _run(tmp_path, name, *overrides):
    from continuum import case, runner
    out = tmp_path / name
    s = runner.run(case.load(CASE, list(overrides)), out_dir=out, progress=False)
    assert s["status"] == "ok"
    return out


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("lamb"), "default")


def test_case_matches_the_exact_solution_and_a_broken_solver_does_not(default_run, tmp_path):
    s, t, v_run, v_ex, e = lamb.compare(default_run)
    assert s["x"] == pytest.approx([-0.02, 0.01, 0.02, 0.03], abs=1e-12) and s["F0"] == 1000.0
    assert e < 0.08                                        # measured 6.2 % at the default 0.5 mm
    # the window holds the whole Rayleigh pulse at every receiver and no reflection: from the
    # box (130 x 50 mm, load at the centre) by hand, 30 mm / c_R + T and (65 + 35) mm / c_p
    passed, reflected = lamb.window(s)
    c_r = lamb.rayleigh_speed(CP, CS)
    assert passed == pytest.approx(0.03 / c_r + 1e-5, rel=1e-12) and reflected == pytest.approx(0.1 / CP, rel=1e-12)
    assert passed < t[-1] < reflected
    # the FE's own symmetry: v_y even, v_x odd between the receivers at -20 and +20 mm
    assert np.linalg.norm(v_run[0, 1] - v_run[2, 1]) < 0.05 * np.linalg.norm(v_run[2, 1])
    assert np.linalg.norm(v_run[0, 0] + v_run[2, 0]) < 0.05 * np.linalg.norm(v_run[2, 0])
    # the same comparison fails a solver that pushes the wrong way or has a 10 % wrong density
    assert lamb.l2_error(t, -v_run, v_ex) > 1.5
    wrong = _run(tmp_path, "heavy", "material.density=2530")
    _, t2, v2, _, _ = lamb.compare(wrong)
    v_ex2 = np.array([lamb.surface_velocity(x, t2, s["F0"], s["T"], E, NU, RHO) for x in s["x"]])
    assert lamb.l2_error(t2, v2, v_ex2) > 0.3


def test_case_error_falls_at_second_order(default_run, tmp_path):
    e1 = lamb.compare(default_run)[-1]
    e2 = lamb.compare(_run(tmp_path, "fine", "mesh.nx=520", "mesh.ny=200"))[-1]
    assert 1.6 < np.log2(e1 / e2) < 2.4                    # P1: about 2 (measured 1.8 from 0.5 to 0.25 mm)


def test_case_order_2(default_run, tmp_path):
    """6-node triangles ([mesh] order = 2), once continuum.mesh.to_quadratic exists: on the 1 mm
    mesh (the default's node count) more accurate than P1 on the 0.5 mm mesh, and converging."""
    from continuum import mesh
    if not hasattr(mesh, "to_quadratic"):
        pytest.skip("continuum.mesh.to_quadratic does not exist yet")
    e_p1 = lamb.compare(default_run)[-1]
    e_coarse, e_fine = (lamb.compare(_run(tmp_path, f"p2_{nx}", f"mesh.nx={nx}", f"mesh.ny={nx * 5 // 13}",
                                          "mesh.order=2"))[-1] for nx in (65, 130))
    assert e_fine < e_p1 and np.log2(e_coarse / e_fine) > 1.0


def test_lamb_command(default_run, tmp_path, capsys):
    assert lamb.main([str(default_run)]) == 0
    out = capsys.readouterr().out
    assert "relative L2 error of the surface velocities" in out and "x = +30.00 mm" in out
    assert lamb.main([str(tmp_path)]) == 2                 # no run there
    assert "summary.json" in capsys.readouterr().err
    bad = tmp_path / "cut"                                 # a history without the probes' columns
    bad.mkdir()
    (bad / "summary.json").write_text((default_run / "summary.json").read_text())
    (bad / "history.csv").write_text("time,kinetic\n0.0,0.0\n1e-6,0.0\n")
    assert lamb.main([str(bad)]) == 2
    assert "missing ['p0_vx'" in capsys.readouterr().err
    (bad / "summary.json").write_text('{"status": "ok", "resolved_case": {"material": 3}}')
    assert lamb.main([str(bad)]) == 2
    assert "expected the resolved case" in capsys.readouterr().err
    with pytest.raises(lamb.LambError, match="sin\\^4"):
        lamb.pulse_duration([0.0, 1e-5, 2e-5], [0.0, 0.5, 0.0], "case.toml")
    with pytest.raises(lamb.LambError, match="too coarsely"):       # on the pulse, but 3 points
        lamb.pulse_duration([0.0, 1e-5, 2e-5], [0.0, 1.0, 0.0], "case.toml")
