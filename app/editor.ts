/**
 * The rig editor (issue 12): a panel folder that makes any character elastic
 * without writing rig JSON by hand, the way Magica Cloth, Kawaii Physics or
 * Blender's vertex groups are set up: pick the chains, set the lattices, paint
 * the vertices, see it, save it.
 *
 * - Limbs: any chain of the skeleton (a root bone down to an effector bone),
 *   which of its bones stretches, the stretch limit. Arms, legs, neck, tail:
 *   the app sends the limb whose role fits a click (reaching.ts).
 * - Lattices, per bone: degree along and across, padding, and the selection:
 *   by skin weight with a threshold, painted on the mesh with a brush, or a
 *   vertex-list file.
 * - Every change rebuilds the character at once (the live preview is the
 *   real thing: `ElasticApp.replaceRig`), shows the lattice boxes and the
 *   selected vertices, and lists the rig checks' warnings
 *   (`Character.rigWarnings`) in its own panel.
 * - Save / load: the rig JSON (`formatRig`: canonical, parses with the CLI's
 *   `--rig`, round-trips byte-stable) and vertex-list files.
 *
 * The working rig is plain JSON data (`RigDesc`); an edit that the core
 * refuses (a bone that is not a descendant, a lattice that selects nothing)
 * leaves the previous character running and says why.
 */
import GUI, { type Controller } from 'lil-gui';
import * as THREE from 'three';
import { formatRig, parseRig, LATTICE_RIG_DEFAULTS, type LatticeRigDesc, type RigDesc, formatVertexList, parseVertexList } from 'elastic-ffd/core';
import type { ElasticApp } from './app.ts';

export interface EditorHooks {
  notice(text: string, kind: 'error' | 'info'): void;
}

/** What `state().editor` shows (docs/app.md). */
export interface EditorState {
  editing: boolean;
  painting: boolean;
  erase: boolean;
  /** Brush radius, fraction of the character height. */
  brush: number;
  /** The lattice the lattice controls and the brush work on (bone name), or null. */
  lattice: string | null;
  /** Vertices the current lattice selects (as built). */
  selected: number;
  /** The working rig (a copy). */
  rig: RigDesc;
  /** The last save: file name and text (what was downloaded), or null. */
  lastSave: { name: string; text: string } | null;
  warnings: { code: string; where: string; message: string }[];
  /** The lattices as built: bone, vertices selected, and the centre of those vertices now (world, and on screen in CSS px). */
  lattices: { bone: string; vertices: number; centre: [number, number, number]; screen: [number, number] }[];
}

const clone = <T>(v: T): T => JSON.parse(JSON.stringify(v)) as T;

export class RigEditor {
  readonly folder: GUI;
  editing = false;
  painting = false;
  erase = false;
  /** Brush radius, fraction of the character height. */
  brush = 0.035;
  rig!: RigDesc;
  lattice: string | null = null;
  lastSave: { name: string; text: string } | null = null;

  private readonly app: ElasticApp;
  private readonly hooks: EditorHooks;
  private readonly ui = { limb: '', root: '', effector: '', stretching: '', maxStretch: 2.5, along: 3, across1: 2, across2: 2, padding: 0.08, mode: 'weights', threshold: 0.05 };
  private cLimb!: Controller;
  private cRoot!: Controller;
  private cEffector!: Controller;
  private cStretching!: Controller;
  private cLattice!: Controller;
  private readonly latticeControls: Controller[] = [];
  private points: THREE.Points | null = null;
  /** The rig checks of the character as last built (sync()). */
  private warnings: { code: string; where: string; message: string }[] = [];
  private paintingStroke = false;
  private readonly raycaster = new THREE.Raycaster();
  private readonly ndc = new THREE.Vector2();
  private readonly input: HTMLInputElement;
  private readonly checks: HTMLDivElement;

  constructor(app: ElasticApp, hooks: EditorHooks) {
    this.app = app;
    this.hooks = hooks;
    this.input = document.createElement('input');
    this.input.type = 'file';
    this.input.accept = '.json,application/json';
    this.input.id = 'rig-file-input';
    this.input.hidden = true;
    document.body.appendChild(this.input);

    // Its own panel, on the left (the main panel is on the right): a mode of its own.
    const f = new GUI({ title: 'Rig editor' });
    f.domElement.id = 'rig-editor';
    // Top left under the overlay (its stats and chart end at about 190 px), clear of the scene's middle.
    Object.assign(f.domElement.style, { left: '8px', right: 'auto', top: '196px', maxHeight: 'calc(100vh - 240px)', overflowY: 'auto' });
    this.folder = f;
    f.add(this, 'editing').name('edit the rig').onChange(() => this.sync());
    f.add(app, 'limbChoice', { 'auto (arms; legs low, head high)': 'auto', arms: 'arm', legs: 'leg', 'neck / head': 'neck', tail: 'tail' }).name('a click sends');
    const limbs = f.addFolder('Limbs');
    this.cLimb = limbs.add(this.ui, 'limb', []).name('limb');
    limbs.add({ remove: () => this.removeLimb(this.ui.limb) }, 'remove').name('remove this limb');
    this.cRoot = limbs.add(this.ui, 'root', []).name('new limb: from bone').onChange(() => this.refreshChainChoices());
    this.cEffector = limbs.add(this.ui, 'effector', []).name('down to bone').onChange(() => this.refreshChainChoices());
    this.cStretching = limbs.add(this.ui, 'stretching', []).name('stretching bone');
    limbs.add({ add: () => this.addLimb(this.ui.root, this.ui.effector, [this.ui.stretching]) }, 'add').name('add limb');
    limbs.add(this.ui, 'maxStretch', 1, 4, 0.05).name('max stretch').onFinishChange((v: number) => this.edit((r) => { r.dynamics = { ...r.dynamics, maxStretch: v }; }));

    const lat = f.addFolder('Lattice');
    this.cLattice = lat.add(this, 'lattice', []).name('lattice on bone').onChange(() => this.readLattice());
    const setDegree = () => this.setLattice(this.lattice!, { degree: [this.ui.along, this.ui.across1, this.ui.across2] });
    this.latticeControls.push(
      lat.add(this.ui, 'along', 1, 8, 1).name('lattice degree along').onFinishChange(setDegree),
      lat.add(this.ui, 'across1', 1, 8, 1).name('lattice degree across (1)').onFinishChange(setDegree),
      lat.add(this.ui, 'across2', 1, 8, 1).name('lattice degree across (2)').onFinishChange(setDegree),
      lat.add(this.ui, 'padding', 0, 1, 0.01).name('padding (bone lengths)').onFinishChange((v: number) => this.setLattice(this.lattice!, { padding: v })),
      lat.add(this.ui, 'mode', { 'skin weights': 'weights', 'painted / list': 'list' }).name('selection').onChange((m: string) => (m === 'weights' ? this.selectByWeight(this.lattice!, this.ui.threshold) : this.selectList(this.lattice!, this.selectedVertices()))),
      lat.add(this.ui, 'threshold', 0, 1, 0.01).name('weight threshold').onFinishChange((v: number) => this.selectByWeight(this.lattice!, v)),
    );
    lat.add(this, 'painting').name('paint vertices').onChange(() => this.showEditing());
    lat.add(this, 'erase').name('brush erases');
    lat.add(this, 'brush', 0.005, 0.2, 0.005).name('brush radius (heights)');
    lat.add({ load: () => void this.uploadVertexList() }, 'load').name('load vertex list…');
    lat.add({ save: () => this.saveVertexList(this.lattice!) }, 'save').name('save vertex list');

    // The rig checks of the character as built, in the editor's own panel (not over the scene).
    this.checks = document.createElement('div');
    this.checks.id = 'rig-checks';
    Object.assign(this.checks.style, { padding: '4px 8px', fontSize: '11px', lineHeight: '1.35', whiteSpace: 'pre-wrap', color: '#ffd27a', maxHeight: '9em', overflowY: 'auto' });
    f.$children.appendChild(this.checks);
    f.add({ save: () => this.saveRig() }, 'save').name('save rig.json');
    f.add({ load: () => void this.uploadRig() }, 'load').name('load rig.json…');
    f.close();
    this.sync();
  }

  // ---------------------------------------------------------------- model of the edit

  /** Reads the current character's rig into the editor (after a new character is installed). */
  sync(): void {
    const c = this.app.character;
    if (!c) return;
    this.rig = clone(c.rig) as RigDesc;
    // The checks build a probe character: only while editing (not on every load).
    this.warnings = this.editing ? c.rigWarnings().map((w) => ({ code: w.code, where: w.where, message: w.message })) : [];
    this.checks.textContent = !this.editing ? '' : this.warnings.length ? `rig checks:\n${this.warnings.map((x) => `• ${x.where}: ${x.message}`).join('\n')}` : 'rig checks: no warnings';
    const names = c.skeleton.names as string[];
    this.cRoot = this.cRoot.options(names).name('new limb: from bone').onChange(() => this.refreshChainChoices());
    if (!names.includes(this.ui.root)) this.ui.root = names[0];
    this.cRoot.updateDisplay();
    this.refreshChainChoices();
    this.refreshLimbs();
    const bones = this.latticeBones();
    if (!this.lattice || !bones.includes(this.lattice)) this.lattice = bones[0] ?? null;
    this.cLattice = this.cLattice.options(bones).name('lattice on bone').onChange(() => this.readLattice());
    this.cLattice.updateDisplay();
    this.readLattice();
    this.ui.maxStretch = this.rig.dynamics?.maxStretch ?? c.options.maxStretch;
    this.showEditing();
  }

  /** Bones with a lattice, as the character builds them (the rig's, then the limbs' elastic bones). */
  latticeBones(): string[] {
    return this.app.character.lattices.map((l) => l.boneName);
  }

  /** Applies `change` to a copy of the working rig and rebuilds the character with it; false (and a message) when the core refuses it. */
  edit(change: (rig: RigDesc) => void): boolean {
    const next = clone(this.rig);
    change(next);
    const c = this.app.character;
    const n = c.positions.length / 3;
    try {
      const rig = parseRig(JSON.parse(JSON.stringify(next)), { names: c.skeleton.names, parents: c.skeleton.parents }, 'rig', { vertexCount: n });
      this.app.replaceRig(rig); // setCharacter -> onCharacterChanged -> sync()
    } catch (e) {
      this.hooks.notice(`Rig edit refused: ${e instanceof Error ? e.message : String(e)}`, 'error');
      return false;
    }
    return true;
  }

  /** The bones from `root` down to `effector` (effector first walking up), or null when effector is not below root. */
  chain(root: string, effector: string): string[] | null {
    const sk = this.app.character.skeleton;
    const r = sk.names.indexOf(root);
    const out: string[] = [];
    for (let b = sk.names.indexOf(effector); b >= 0; b = sk.parents[b]) {
      out.unshift(sk.names[b]);
      if (b === r) return out;
    }
    return null;
  }

  addLimb(root: string, effector: string, elastic: string[], name?: string): boolean {
    const chain = this.chain(root, effector);
    if (!chain || chain.length < 2) {
      this.hooks.notice(`Rig edit refused: '${effector}' is not below '${root}' (a limb runs from a bone down to its effector, two bones at least).`, 'error');
      return false;
    }
    const limbName = name ?? this.uniqueLimbName(effector);
    return this.edit((r) => { r.limbs.push({ name: limbName, chain, elastic }); });
  }

  removeLimb(name: string): boolean {
    return this.edit((r) => { r.limbs = r.limbs.filter((l) => l.name !== name); });
  }

  /** Changes the lattice on `bone` (adds it to the rig's lattices if it came from a limb's elastic bone). */
  setLattice(bone: string, change: Partial<Omit<LatticeRigDesc, 'bone'>>): boolean {
    return this.edit((r) => {
      let l = r.lattices.find((x) => x.bone === bone);
      if (!l) { l = { bone, ...clone(LATTICE_RIG_DEFAULTS) }; r.lattices.push(l); }
      Object.assign(l, clone(change));
    });
  }

  selectByWeight(bone: string, threshold: number): boolean {
    return this.setLattice(bone, { selection: { mode: 'weights', threshold, includeDescendants: false } });
  }

  selectList(bone: string, vertices: ArrayLike<number>): boolean {
    return this.setLattice(bone, { selection: { mode: 'list', vertices: Array.from(vertices).sort((a, b) => a - b) } });
  }

  /** Vertices the current lattice selects, as built. */
  selectedVertices(): number[] {
    const l = this.app.character.lattices.find((x) => x.boneName === this.lattice);
    return l ? Array.from(l.selection.indices) : [];
  }

  /**
   * One dab of the brush at client (CSS px) coordinates: the vertices within
   * the brush radius of the point of the mesh under the pointer join the
   * current lattice's list (leave it, with `erase`). Returns how many changed;
   * the character is rebuilt with the new list.
   */
  paintAt(clientX: number, clientY: number, erase = this.erase): number {
    const lat = this.lattice;
    if (!lat) return 0;
    const hit = this.pick(clientX, clientY);
    if (!hit) return 0;
    const c = this.app.character, p = c.positions, r = this.brush * this.app.height;
    const set = new Set(this.selectedVertices());
    let changed = 0;
    for (let v = 0; v < p.length / 3; v++) {
      if (Math.hypot(p[v * 3] - hit.x, p[v * 3 + 1] - hit.y, p[v * 3 + 2] - hit.z) > r) continue;
      if (erase ? set.delete(v) : !set.has(v) && set.add(v)) changed++;
    }
    if (changed && set.size > 0) this.selectList(lat, [...set]);
    else if (changed) this.hooks.notice(`The lattice on '${lat}' would select no vertex: keep at least one.`, 'error');
    return changed;
  }

  /** The point of the character's mesh under the pointer (world space), or null. */
  private pick(clientX: number, clientY: number): THREE.Vector3 | null {
    const app = this.app;
    const rect = app.stage.renderer.domElement.getBoundingClientRect();
    this.ndc.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(this.ndc, app.stage.camera);
    // Pick against the CPU-deformed positions (the GPU view's are in its shader).
    if (!app.character.options.cpuDeform) app.character.refresh();
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(app.character.positions, 3));
    geom.setIndex(new THREE.BufferAttribute(app.character.model.mesh.indices, 1));
    const mesh = new THREE.Mesh(geom, new THREE.MeshBasicMaterial({ side: THREE.DoubleSide }));
    const hit = this.raycaster.intersectObject(mesh, false)[0];
    geom.dispose();
    return hit ? hit.point.clone() : null;
  }

  // ---------------------------------------------------------------- files

  /** The working rig as a file (downloaded; kept in lastSave). */
  saveRig(): string {
    const text = formatRig(this.app.character.rig);
    this.download('rig.json', text);
    return text;
  }

  saveVertexList(bone: string): string {
    const text = formatVertexList(bone, this.selectedVerticesOf(bone));
    this.download(`${bone}.vertices.json`, text);
    return text;
  }

  /** Loads a rig file's text (checked against this character's skeleton). A `selection.file` needs its list loaded after it. */
  loadRig(text: string, name = 'rig.json'): boolean {
    const c = this.app.character;
    try {
      const json = JSON.parse(text.replace(/^\uFEFF/, '')) as unknown;
      const rig = parseRig(json, { names: c.skeleton.names, parents: c.skeleton.parents }, name, { vertexCount: c.positions.length / 3 });
      const pending = rig.lattices.filter((l) => l.selection.mode === 'list' && !l.selection.vertices);
      for (const l of pending) l.selection = { ...LATTICE_RIG_DEFAULTS.selection };
      this.rig = rig;
      const ok = this.edit(() => {});
      if (ok && pending.length) this.hooks.notice(`${name}: load the vertex-list file(s) of ${pending.map((l) => `'${l.bone}'`).join(', ')} too (they select by skin weight until then).`, 'info');
      return ok;
    } catch (e) {
      this.hooks.notice(`Cannot use ${name}: ${e instanceof Error ? e.message : String(e)}`, 'error');
      return false;
    }
  }

  /** Loads a vertex-list file's text: its bone's lattice selects those vertices. */
  loadVertexList(text: string, name = 'vertices.json'): boolean {
    const c = this.app.character;
    try {
      const list = parseVertexList(JSON.parse(text.replace(/^\uFEFF/, '')), c.skeleton.names, c.positions.length / 3, name);
      const bone = c.skeleton.names[list.bone];
      this.lattice = bone;
      return this.selectList(bone, list.vertices);
    } catch (e) {
      this.hooks.notice(`Cannot use ${name}: ${e instanceof Error ? e.message : String(e)}`, 'error');
      return false;
    }
  }

  state(): EditorState {
    return {
      editing: this.editing, painting: this.painting, erase: this.erase, brush: this.brush, lattice: this.lattice,
      selected: this.selectedVertices().length, rig: clone(this.rig), lastSave: this.lastSave ? { ...this.lastSave } : null,
      warnings: this.warnings.map((w) => ({ ...w })),
      lattices: this.app.character.lattices.map((l) => {
        const p = this.app.character.positions, idx = l.selection.indices;
        let x = 0, y = 0, z = 0;
        for (let q = 0; q < idx.length; q++) { x += p[idx[q] * 3]; y += p[idx[q] * 3 + 1]; z += p[idx[q] * 3 + 2]; }
        const n = Math.max(1, idx.length), centre: [number, number, number] = [x / n, y / n, z / n];
        return { bone: l.boneName, vertices: idx.length, centre, screen: this.app.screenOf(centre) };
      }),
    };
  }

  // ---------------------------------------------------------------- pointer (main.ts forwards; true = handled)

  pointerDown(e: PointerEvent): boolean {
    if (!(this.editing && this.painting)) return false;
    this.paintingStroke = true;
    this.paintAt(e.clientX, e.clientY, this.erase || e.altKey);
    return true;
  }

  pointerMove(e: PointerEvent): boolean {
    if (!this.paintingStroke) return false;
    this.paintAt(e.clientX, e.clientY, this.erase || e.altKey);
    return true;
  }

  pointerUp(_e: PointerEvent): boolean {
    if (!this.paintingStroke) return false;
    this.paintingStroke = false;
    return true;
  }

  /** Per frame: the selected-vertex dots follow the deformed mesh. */
  frame(): void {
    if (this.points) (this.points.geometry.getAttribute('position') as THREE.BufferAttribute).needsUpdate = true;
  }

  // ---------------------------------------------------------------- internals

  private selectedVerticesOf(bone: string): number[] {
    const l = this.app.character.lattices.find((x) => x.boneName === bone);
    return l ? Array.from(l.selection.indices) : [];
  }

  private uniqueLimbName(effector: string): string {
    const base = effector.replace(/[^A-Za-z0-9_.-]/g, '') || 'limb';
    let name = base, k = 2;
    while (this.rig.limbs.some((l) => l.name === name)) name = `${base}.${k++}`;
    return name;
  }

  private refreshLimbs(): void {
    const names = this.rig.limbs.map((l) => l.name);
    if (!names.includes(this.ui.limb)) this.ui.limb = names[0] ?? '';
    this.cLimb = this.cLimb.options(names).name('limb');
    this.cLimb.updateDisplay();
  }

  /** The effector choices below the root, and the stretching bone choices of that chain. */
  private refreshChainChoices(): void {
    const sk = this.app.character.skeleton;
    const r = sk.names.indexOf(this.ui.root);
    const below = sk.names.filter((_, b) => b > r && b < sk.subtreeEnd[r]);
    if (!below.includes(this.ui.effector)) this.ui.effector = below[below.length ? Math.min(1, below.length - 1) : 0] ?? '';
    this.cEffector = this.cEffector.options(below).name('down to bone').onChange(() => this.refreshChainChoices());
    const chain = this.chain(this.ui.root, this.ui.effector) ?? [];
    const stretchable = chain.slice(0, -1);
    if (!stretchable.includes(this.ui.stretching)) this.ui.stretching = stretchable[stretchable.length - 1] ?? '';
    this.cStretching = this.cStretching.options(stretchable).name('stretching bone');
    this.cEffector.updateDisplay();
    this.cStretching.updateDisplay();
  }

  private readLattice(): void {
    const d = this.rig.lattices.find((l) => l.bone === this.lattice) ?? { bone: this.lattice ?? '', ...LATTICE_RIG_DEFAULTS };
    [this.ui.along, this.ui.across1, this.ui.across2] = d.degree;
    this.ui.padding = d.padding;
    this.ui.mode = d.selection.mode;
    if (d.selection.mode === 'weights') this.ui.threshold = d.selection.threshold;
    for (const c of this.latticeControls) c.updateDisplay();
    this.showEditing();
  }

  /** Lattice boxes and the selected vertices while editing; orbiting stays off while the brush is on. */
  private showEditing(): void {
    const app = this.app;
    if (this.editing) { app.display.lattices = true; app.applyDisplay(); }
    app.stage.controls.enabled = !(this.editing && this.painting);
    if (this.points) { this.points.removeFromParent(); this.points.geometry.dispose(); (this.points.material as THREE.Material).dispose(); this.points = null; }
    if (!this.editing || !app.character) return;
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(app.character.positions, 3));
    geom.setIndex(this.selectedVertices());
    this.points = new THREE.Points(geom, new THREE.PointsMaterial({ color: 0xff3d7f, size: 4, sizeAttenuation: false, depthTest: false }));
    this.points.name = 'editor-selection';
    this.points.renderOrder = 10;
    this.points.frustumCulled = false;
    app.stage.scene.add(this.points);
  }

  private download(name: string, text: string): void {
    this.lastSave = { name, text };
    const url = URL.createObjectURL(new Blob([text], { type: 'application/json' }));
    const a = document.createElement('a');
    a.href = url;
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10_000);
  }

  private async upload(): Promise<{ name: string; text: string } | null> {
    return new Promise((resolve) => {
      this.input.onchange = async () => {
        const f = this.input.files?.[0];
        this.input.value = '';
        resolve(f ? { name: f.name, text: await f.text() } : null);
      };
      this.input.click();
    });
  }

  private async uploadRig(): Promise<void> {
    const f = await this.upload();
    if (f) this.loadRig(f.text, f.name);
  }

  private async uploadVertexList(): Promise<void> {
    const f = await this.upload();
    if (f) this.loadVertexList(f.text, f.name);
  }
}
