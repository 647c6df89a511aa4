"""What a user composes runs compiled: ratios against python-control.

Two diagrams, each run on the default engine (``engine='auto'``, which
compiles them) and on ``engine='python-control'`` with the same call, in one
process, warm kernel cache (the first compiled call is not timed; its
compile time is printed):

1. README's Jupyter snippet: the Fig. 5 loop of this project's blocks, 60 s,
   ``sb.simulate(loop, 60.0, X0=x0)`` as written (error estimate included).
2. The Fig. 3 loop written the way a python-control user writes it: five
   plain ``ct.nlsys`` blocks (target, potential gradient, filter, sliding
   law with the on-line gain (13), plant) whose functions return arrays and
   read ``params[...]``, wired by ``ct.interconnect``
   (``smtrack_blocks.paper.examples.fig3_nlsys_loop``).  Both engines at
   RK4, 1 ms (the python-control engine's default), so they do the same
   arithmetic; the steady-state distance of both is printed.

   Also the composing guide's "Your own blocks" loop: a ``ct.nlsys`` cart
   and the ``sb.equation_block`` proportional law, its 20 s step response,
   both engines at RK4 1 ms.

3. The Fig. 5 loop with the exported plant as a Model Exchange FMU (FMI 2
   and 3): the same FMU block on both engines (RK4, 1 ms); the sampled
   Fig. 5 loop with the plant as a Co-Simulation FMU (h = 1 ms), compiled
   against python-control's discrete iteration; and the cost of one
   evaluation of the ME block from compiled code.

Run: ``python benchmarks/compose_speed.py [--repeats 5] [--python-repeats 1]
[--fmu-horizon 10] [--only-fmu | --only-user]``.
Prints medians and the ratios.
"""

from __future__ import annotations

import argparse
import statistics
import time

import control as ct
import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.paper import examples


def _cart(t, x, u, params):                   # m v' = f - c v - k x
    m, c = params["m"], params.get("c", 0.5)
    return np.array([x[1], (u[0] - c * x[1] - 3.0 * x[0]) / m])


def readme_user_loop() -> ct.InterconnectedSystem:
    """The "Your own blocks, fast" loop of the composing guide, as written."""
    plant = ct.nlsys(_cart, lambda t, x, u, params: x[0:1], inputs=["f"],
                     outputs=["y"], states=2, name="plant",
                     params={"m": 2.0})

    @sb.equation_block(inputs=["r", "y"], outputs=["f"], params={"kp": 4.0})
    def proportional(t, x, u, kp):
        return kp * (u[0] - u[1])

    return ct.interconnect([plant, proportional(kp=6.0)], inputs="r",
                           outputs="y", name="loop")


def steady_distance(response, window: float = 20.0) -> float:
    y = np.asarray(response.outputs)
    d = np.hypot(y[0] - y[2], y[1] - y[3])
    return float(d[response.time >= response.time[-1] - window].max())


def median_seconds(call, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--python-repeats", type=int, default=1)
    parser.add_argument("--fmu-horizon", type=float, default=10.0)
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--only-fmu", action="store_true")
    only.add_argument("--only-user", action="store_true",
                      help="only the users' blocks (2.)")
    args = parser.parse_args()
    if args.only_fmu:
        fmu_figures(args)
        return
    if not args.only_user:
        snippet_figures(args)
    user_figures(args)
    if not args.only_user:
        fmu_figures(args)


def snippet_figures(args) -> None:
    """1. README's Jupyter snippet, as written."""
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0)
    x0 = sb.initial_state(loop, xt=[1, 1])
    start = time.perf_counter()
    sb.simulate(loop, 60.0, initial_state=x0)
    print(f"snippet: first call (compile or cache load) "
          f"{time.perf_counter() - start:.2f} s")
    fast, r_fast = median_seconds(lambda: sb.simulate(loop, 60.0, initial_state=x0),
                                  args.repeats)
    slow, r_slow = median_seconds(
        lambda: sb.simulate(loop, 60.0, initial_state=x0, engine="python-control"),
        args.python_repeats)
    d_fast = sb.metrics.summary(r_fast, warn=False)
    d_slow = sb.metrics.summary(r_slow, warn=False)
    key = "steady_state_max_distance"
    # Not the same accuracy: the default engine's figure is converged (its
    # error estimate says so), the python-control engine's RK4 at 1 ms is
    # not; the ratio is labelled with that engine's error.
    error = abs(d_slow[key] - d_fast[key]) / d_fast[key]
    print(f"snippet (Fig. 5 loop, 60 s, sb.simulate(loop, 60.0, X0=x0)): "
          f"default engine ({r_fast.solver['engine']}, "
          f"{r_fast.solver['method']}) {fast * 1e3:.1f} ms, python-control "
          f"engine ({r_slow.solver['method']}) {slow:.1f} s: "
          f"{slow / fast:.0f}x; steady-state distance {d_fast[key]:.5f} "
          f"(estimated error {d_fast.error[key]:.1e}) vs {d_slow[key]:.5f} "
          f"(python-control engine {100 * error:.1f} % off)")



def user_figures(args) -> None:
    """2. The Fig. 3 loop as plain ct.nlsys blocks, and the guide's loop of
    a ct.nlsys and an equation block."""
    key = "steady_state_max_distance"
    user = examples.fig3_nlsys_loop()
    x0 = examples.fig3_initial_state(user)
    run = dict(method="rk4", error_estimate=False)
    start = time.perf_counter()
    sb.simulate(user, 60.0, initial_state=x0, **run)
    print(f"user nlsys Fig. 3: first call (compile or cache load) "
          f"{time.perf_counter() - start:.2f} s")
    fast, r_fast = median_seconds(lambda: sb.simulate(user, 60.0, initial_state=x0, **run),
                                  args.repeats)
    slow, r_slow = median_seconds(
        lambda: sb.simulate(user, 60.0, initial_state=x0, engine="python-control", **run),
        args.python_repeats)
    a, b = steady_distance(r_fast), steady_distance(r_slow)
    print(f"user nlsys Fig. 3 (5 ct.nlsys blocks, 60 s, RK4 1 ms): default "
          f"engine ({r_fast.solver['engine']}) {fast * 1e3:.1f} ms, "
          f"python-control engine {slow:.1f} s: {slow / fast:.0f}x; "
          f"steady-state distance {a:.6f} vs {b:.6f} "
          f"({abs(a - b) / b:.1e} relative)")
    ref = sb.simulate(sb.scenarios.get("fig3"), error_estimate=False)
    print(f"   the project's Fig. 3 loop at the defaults: "
          f"{sb.metrics.summary(ref, warn=False)[key]:.6f}")

    loop = readme_user_loop()
    run = dict(method="rk4", dt=1e-3, error_estimate=False)
    sb.step_response(loop, 20.0, **run)           # compile or cache load
    fast, r_fast = median_seconds(
        lambda: sb.step_response(loop, 20.0, **run), args.repeats)
    slow, r_slow = median_seconds(
        lambda: sb.step_response(loop, 20.0, engine="python-control",
                                 **run), args.python_repeats)
    gap = float(np.max(np.abs(np.asarray(r_fast.outputs)
                              - np.asarray(r_slow.outputs))))
    print(f"the guide's own-blocks loop (ct.nlsys cart + equation_block law, "
          f"20 s step, RK4 1 ms): default engine "
          f"({r_fast.solver['engine']}) {fast * 1e3:.2f} ms, python-control "
          f"engine {slow:.2f} s: {slow / fast:.0f}x; largest output "
          f"difference {gap:.1e}")


def fmu_figures(args) -> None:
    """The Fig. 5 loop with the exported plant FMU (ME): the same block on
    both engines, RK4 at 1 ms over ``--fmu-horizon``; and the cost of one
    evaluation of the FMU block from compiled code (four FMI calls)."""
    import tempfile
    import warnings

    import numba

    from smtrack_blocks.compiled.runtime.jitting import jitted
    from smtrack_blocks.fmu import export_plant, fmu_block

    folder = tempfile.mkdtemp(prefix="smtrack_bench_")
    for version in (2, 3):
        path = export_plant(f"{folder}/plant{version}.fmu",
                            fmi_version=version)
        plant = fmu_block(path, "ME", name="plant")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, plant=plant,
                                   plant_signals={"u": "u", "xp": "x",
                                                  "vp": "v"})
        x0 = sb.initial_state(loop, xt=[1, 1])
        run = dict(method="rk4", error_estimate=False)
        horizon = args.fmu_horizon
        start = time.perf_counter()
        sb.simulate(loop, horizon, initial_state=x0, **run)
        first = time.perf_counter() - start
        fast, r_fast = median_seconds(
            lambda: sb.simulate(loop, horizon, initial_state=x0, **run), args.repeats)
        slow, r_slow = median_seconds(
            lambda: sb.simulate(loop, horizon, initial_state=x0, engine="python-control",
                                **run), args.python_repeats)
        gap = float(np.max(np.abs(r_fast.outputs - r_slow.outputs)))
        print(f"FMI {version} ME plant in the Fig. 5 loop ({horizon:g} s, RK4 "
              f"1 ms): compiled {fast * 1e3:.1f} ms (first call, compiling: "
              f"{first:.1f} s), python-control {slow:.1f} s: "
              f"{slow / fast:.0f}x; largest difference {gap:.1e}")

        from smtrack_blocks.blocks.rates import sampled_loop

        python_loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0)
        cs_loop = sampled_loop(python_loop, 1e-3, replace={
            "plant": fmu_block(path, "CS", dt=1e-3, name="plant")})
        start = time.perf_counter()
        sb.simulate(cs_loop, horizon, initial_state=x0)
        first = time.perf_counter() - start
        fast, r_fast = median_seconds(
            lambda: sb.simulate(cs_loop, horizon, initial_state=x0), args.repeats)
        slow, r_slow = median_seconds(
            lambda: sb.simulate(cs_loop, horizon, initial_state=x0,
                                engine="python-control"),
            args.python_repeats)
        gap = float(np.max(np.abs(r_fast.outputs - r_slow.outputs)))
        print(f"FMI {version} CS plant in the sampled Fig. 5 loop "
              f"({horizon:g} s, h = 1 ms): compiled {fast * 1e3:.1f} ms "
              f"(first call, compiling: {first:.1f} s), python-control "
              f"{slow:.1f} s: {slow / fast:.0f}x; largest difference "
              f"{gap:.1e}")

        update = jitted(plant.kernel_definition().update)

        @numba.njit
        def evaluations(count, x, u, dx):
            for i in range(count):
                update(1e-6 * i, x, u, (), dx)
            return dx[0]

        x, u, dx = np.zeros(4), np.zeros(2), np.zeros(4)
        evaluations(10, x, u, dx)
        count = 1_000_000
        seconds, _ = median_seconds(lambda: evaluations(count, x, u, dx),
                                    args.repeats)
        print(f"   one evaluation of the FMU's derivatives from compiled "
              f"code (SetTime, SetContinuousStates, SetReal/Float64, "
              f"GetDerivatives): {seconds / count * 1e9:.0f} ns, "
              f"{seconds / count / 4 * 1e9:.0f} ns per FMI call")


if __name__ == "__main__":
    main()
