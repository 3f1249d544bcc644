/**
 * The app's "Forces" folder (issue 10, app/forces.ts) in Chromium: the gravity
 * and wind toggles reach the Character's options, the colliders toggle turns
 * the body colliders on, "show colliders" draws them (more triangles drawn),
 * the GPU path runs with them on (and off again) without a refusal,
 * and a shift-click on the character pokes it without an error.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { browserAvailable, openApp, screenshot, state, waitForState, type Session } from '../helpers/browser.ts';
import type { AppState } from '../../app/inspect.ts';

const d = browserAvailable ? describe : describe.skip;

d('app: forces and colliders', () => {
  let s: Session;
  // driven: the page's clock is paused, the waits run its frames (simulated time only)
  beforeAll(async () => { s = await openApp('?dt=0.05&aa=0', undefined, { driven: true }); }, 180_000);
  afterAll(async () => { await s?.close(); });

  it('gravity, wind and colliders toggles set the options; colliders are drawn; shift-click pokes', async () => {
    const p = s.page;
    const box = (name: string) => p.getByRole('checkbox', { name, exact: true });
    await box('gravity').click();
    let st = await waitForState<AppState>(p, (x) => (x.options.gravity as number[])[1] === -9.81, 'gravity on');
    expect(st.options.gravity).toEqual([0, -9.81, 0]);
    await box('wind').click();
    st = await waitForState<AppState>(p, (x) => (x.options.wind as number[])[0] > 0, 'wind on');
    expect(st.options.colliders).toBe('none');
    await box('body colliders').click();
    st = await waitForState<AppState>(p, (x) => x.options.colliders === 'auto', 'colliders on');
    const before = (await waitForState<AppState>(p, (x) => x.frames > st.frames + 2, 'frames')).render.triangles;
    await box('show colliders').click();
    const f0 = (await state<AppState>(p)).frames;
    const shown = await waitForState<AppState>(p, (x) => x.frames > f0 + 2, 'frames with colliders shown');
    expect(shown.render.triangles).toBeGreaterThan(before);
    await screenshot(p, 'app-colliders');
    // a shift-click on an arm, 70% of the way from its shoulder to its hand (the forearm)
    const arm = st.limbs.find((l) => l.arm)!;
    const onArm = arm.chainRoot.map((r, a) => r + 0.7 * (arm.hand[a] - r)) as [number, number, number];
    const [x, y] = await p.evaluate((q) => (window as any).elasticFFD.screenOf(q), onArm);
    await p.keyboard.down('Shift');
    await p.mouse.click(x, y);
    await p.keyboard.up('Shift');
    const f1 = (await state<AppState>(p)).frames;
    const after = await waitForState<AppState>(p, (x) => x.frames > f1 + 5, 'frames after the poke');
    expect(after.limbs.every((l) => l.target === null)).toBe(true); // a poke is not a reach
    expect(after.limbs.every((l) => l.hand.every(Number.isFinite))).toBe(true);
    // the GPU path keeps the colliders (its vertex shader pushes the reaching arm out: docs/gpu.md)
    const gpu = p.getByRole('checkbox', { name: 'GPU path (vertex shader)' });
    await gpu.click();
    const g = await waitForState<AppState>(p, (x) => x.render.path === 'gpu', 'the GPU path with the colliders on');
    expect(g.render.gpuError).toBeNull();
    expect(g.options.colliders).toBe('auto');
    await box('body colliders').click(); // a colliders rebuild on the GPU path re-lays its attribute, no refusal
    const off = await waitForState<AppState>(p, (x) => x.options.colliders === 'none' && x.frames > g.frames + 2, 'colliders off on the GPU path');
    expect(off.render).toMatchObject({ path: 'gpu', gpuError: null });
    await gpu.click();
    await waitForState<AppState>(p, (x) => x.render.path === 'cpu', 'the CPU path again');
    expect(s.errors).toEqual([]);
  }, 180_000);
});
