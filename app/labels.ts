/**
 * What the objects are and what a click will do (issue 11): a label above
 * each object saying "near", "stretch x1.8" or "out of reach", the label of
 * the object under the pointer highlighted, and a cursor and a hint line that
 * say what a click there does (reach for it, let go, reach toward the ground,
 * release). HTML over the canvas, positioned each drawn frame from the
 * objects' screen positions; nothing here changes the simulation.
 */
import type { ElasticApp } from './app.ts';
import type { SceneObject } from './scene-objects.ts';

/** The words of an object's label. */
export function labelText(o: { kind: string; plannedStretch: number }): string {
  if (o.kind === 'near') return 'near';
  if (o.kind === 'stretch') return `stretch ×${Math.max(1, o.plannedStretch).toFixed(1)}`;
  return 'out of reach';
}

export interface ClickPreview {
  /** CSS cursor for the canvas. */
  cursor: string;
  /** One line: what a click does there ('' for nothing). */
  hint: string;
  /** The object under the pointer, or null. */
  object: string | null;
}

/** What a click at client (CSS px) coordinates would do, without doing it. */
export function previewClick(app: ElasticApp, clientX: number, clientY: number): ClickPreview {
  const p = app.pick(clientX, clientY);
  const c = app.character;
  if (p && 'object' in p) {
    const o = p.object;
    if (o.limb >= 0) return { cursor: 'alias', hint: `click: let go of the ${o.spec.name} (the arm springs back)`, object: o.spec.name };
    const arm = o.spec.large ? 'both arms' : (c.limbs[app.limbFor(o.spec.position)]?.name ?? 'arm');
    const what = o.spec.kind === 'near' ? 'within reach'
      : o.spec.kind === 'stretch' ? `needs a stretch of about ×${o.spec.plannedStretch.toFixed(1)}`
      : 'out of reach: the arm stretches as far as it can';
    return { cursor: 'pointer', hint: `click: ${arm} reaches for the ${o.spec.name} (${what})`, object: o.spec.name };
  }
  if (p && 'ground' in p) {
    if (c.limbs.some((l) => l.target !== null)) return { cursor: 'alias', hint: 'click: release (every arm springs back)', object: null };
    return { cursor: 'crosshair', hint: 'click: reach toward this point of the ground; drag: turn the view', object: null };
  }
  return { cursor: 'default', hint: '', object: null };
}

export class ObjectLabels {
  readonly root: HTMLElement;
  readonly hint: HTMLElement;
  private readonly app: ElasticApp;
  private objects: SceneObject[] = [];
  private readonly els = new Map<string, HTMLElement>();
  private hovered: string | null = null;

  constructor(parent: HTMLElement, app: ElasticApp) {
    this.app = app;
    this.root = document.createElement('div');
    this.root.id = 'object-labels';
    parent.appendChild(this.root);
    this.hint = document.createElement('div');
    this.hint.id = 'click-hint';
    this.hint.hidden = true;
    parent.appendChild(this.hint);
  }

  /** Places the labels (call once per drawn frame). Rebuilds them when the objects changed. */
  update(): void {
    const app = this.app;
    if (app.objects !== this.objects) this.rebuild();
    for (const o of this.objects) {
      const el = this.els.get(o.spec.name)!;
      const p = o.spec.position;
      const [x, y] = app.screenOf([p[0], p[1] + 1.35 * o.spec.radius, p[2]]);
      if (!Number.isFinite(x)) { el.hidden = true; continue; }
      el.hidden = false;
      el.style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px) translate(-50%, -100%)`;
      el.dataset.state = o.held ? 'held' : o.limb >= 0 ? 'reaching' : '';
      el.dataset.hover = o.spec.name === this.hovered ? '1' : '';
    }
  }

  /** The pointer moved over the canvas: cursor, hint, highlighted label. */
  pointer(canvas: HTMLElement, clientX: number, clientY: number): ClickPreview {
    const pv = previewClick(this.app, clientX, clientY);
    canvas.style.cursor = pv.cursor;
    this.hovered = pv.object;
    this.hint.hidden = pv.hint === '';
    this.hint.textContent = pv.hint;
    this.hint.style.transform = `translate(${clientX + 14}px, ${clientY + 16}px)`;
    return pv;
  }

  /** The pointer left the canvas. */
  leave(canvas: HTMLElement): void {
    canvas.style.cursor = 'default';
    this.hovered = null;
    this.hint.hidden = true;
  }

  private rebuild(): void {
    this.objects = this.app.objects;
    this.root.replaceChildren();
    this.els.clear();
    for (const o of this.objects) {
      const el = document.createElement('div');
      el.className = `object-label kind-${o.spec.kind}`;
      el.dataset.object = o.spec.name;
      el.textContent = labelText(o.spec);
      this.root.appendChild(el);
      this.els.set(o.spec.name, el);
    }
  }
}
