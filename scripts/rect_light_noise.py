#!/usr/bin/env python3
"""Equal-time noise of the two rect-light strategies (solid angle, the default, and area).

Renders a high-spp reference (solid-angle sampling, another seed), then each strategy at a few sample counts,
interleaved and alternating the order, and reports for each: median CPU seconds, RMS error
against the reference (`glint compare`: linear EXR values over all pixels and channels), and the
equal-time RMS error (RMS scaled to the solid-angle strategy's CPU time at the same spp,
assuming error ∝ 1/sqrt(time)). The strategy is chosen by GLINT_RECT_SAMPLING (`area` or unset).

    python3 scripts/rect_light_noise.py --scene examples/soft-shadows.toml [--size 128] [--reference-spp 2048]
"""
import argparse, json, os, resource, statistics, subprocess, sys, tempfile

STRATEGIES = ['solid-angle', 'area']

def rms_between(glint, a, b):
    out = subprocess.run([glint, 'compare', a, b], check=True, capture_output=True, text=True).stdout
    return json.loads(out)['rms']

def render(glint, scene, strategy, spp, size, out, seed=None):
    env = dict(os.environ)
    env.pop('GLINT_RECT_SAMPLING', None)
    if strategy == 'area':
        env['GLINT_RECT_SAMPLING'] = 'area'
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([glint, 'render', scene, '-o', out, '--quiet', '--spp', str(spp), '--width', str(size[0]), '--height', str(size[1])] + (['--seed', str(seed)] if seed is not None else []), check=True, env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--scene', default='examples/soft-shadows.toml')
    ap.add_argument('--glint', default='target/release/glint')
    ap.add_argument('--size', type=int, nargs=2, default=[128, 128])
    ap.add_argument('--reference-spp', type=int, default=2048)
    ap.add_argument('--spp', type=int, nargs='+', default=[4, 16])
    ap.add_argument('--repeat', type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as work:
        ref = os.path.join(work, 'reference.exr')
        # another seed, so that the reference's first samples are not the low-spp renders' samples
        cpu = render(a.glint, a.scene, 'solid-angle', a.reference_spp, a.size, ref, seed=987654321)
        print(f'reference: {a.reference_spp} spp solid-angle, {cpu:.1f} CPU s', file=sys.stderr)
        results = []
        for spp in a.spp:
            times = {s: [] for s in STRATEGIES}
            errors = {}
            for r in range(a.repeat):
                for strategy in (STRATEGIES if r % 2 == 0 else list(reversed(STRATEGIES))):
                    out = os.path.join(work, f'{strategy}-{spp}.exr')
                    times[strategy].append(render(a.glint, a.scene, strategy, spp, a.size, out))
                    errors[strategy] = rms_between(a.glint, out, ref)
            base = statistics.median(times['solid-angle'])
            for strategy in STRATEGIES:
                t = statistics.median(times[strategy])
                equal_time = errors[strategy] * (t / base) ** 0.5
                results.append({'strategy': strategy, 'spp': spp, 'cpu_seconds_median': t, 'rms_error': errors[strategy], 'rms_error_at_solid_angle_time': equal_time})
                print(f'{strategy:12s} {spp:5d} spp  CPU {t:7.2f} s  RMS {errors[strategy]:.5f}  equal-time RMS {equal_time:.5f}', file=sys.stderr)
    print(json.dumps({'scene': a.scene, 'size': a.size, 'reference_spp': a.reference_spp, 'results': results}, indent=2))

if __name__ == '__main__':
    main()
