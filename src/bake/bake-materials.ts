/**
 * Carries the look of a source glTF into a baked document (`bake.ts`): its
 * materials (core glTF 2.0 PBR: base colour, metal/roughness, emissive,
 * alpha, double-sidedness, the five core textures with their samplers) and
 * the images they use, copied property by property with `@gltf-transform/core`
 * (no `@gltf-transform/functions`, so it runs wherever core does: Node and the
 * browser).
 *
 * What is not carried, and said so in the returned `dropped` list: material
 * extensions (KHR_materials_*, KHR_texture_transform...), textures that read
 * a texture coordinate set other than TEXCOORD_0 (the model keeps only the
 * first set), and images whose bytes the source document does not hold (a
 * .gltf whose image file was missing).
 */
import type { Document, Material, Texture, TextureInfo } from '@gltf-transform/core';

export interface CopiedMaterials {
  /** Source material index (glTF `materials[i]`) -> the copy in the target document. */
  materials: Map<number, Material>;
  /** One line per thing that could not be carried. */
  dropped: string[];
}

type Slot = 'baseColor' | 'emissive' | 'normal' | 'occlusion' | 'metallicRoughness';

/** Copies the source materials listed in `used` (indices into source.getRoot().listMaterials()). */
export function copyMaterials(target: Document, source: Document, used: Iterable<number>): CopiedMaterials {
  const list = source.getRoot().listMaterials();
  const materials = new Map<number, Material>();
  const dropped = new Set<string>();
  const textures = new Map<Texture, Texture | null>();
  const copyTexture = (tex: Texture, where: string): Texture | null => {
    if (textures.has(tex)) return textures.get(tex)!;
    const image = tex.getImage();
    let out: Texture | null = null;
    if (image && image.byteLength > 0) {
      out = target.createTexture(tex.getName()).setImage(image).setMimeType(tex.getMimeType() || 'image/png');
      const uri = tex.getURI();
      if (uri && !/^data:/i.test(uri)) out.setURI(uri.replace(/^.*[\\/]/, ''));
    } else {
      dropped.add(`${where}: the image's bytes are not in the source (missing file): texture dropped`);
    }
    textures.set(tex, out);
    return out;
  };
  for (const index of used) {
    const m = list[index];
    if (!m) continue;
    const where = `materials[${index}]${m.getName() ? ` '${m.getName()}'` : ''}`;
    const c = target.createMaterial(m.getName())
      .setBaseColorFactor(m.getBaseColorFactor())
      .setEmissiveFactor(m.getEmissiveFactor())
      .setMetallicFactor(m.getMetallicFactor())
      .setRoughnessFactor(m.getRoughnessFactor())
      .setAlphaMode(m.getAlphaMode())
      .setAlphaCutoff(m.getAlphaCutoff())
      .setDoubleSided(m.getDoubleSided())
      .setNormalScale(m.getNormalScale())
      .setOcclusionStrength(m.getOcclusionStrength());
    const slots: [Slot, Texture | null, TextureInfo | null][] = [
      ['baseColor', m.getBaseColorTexture(), m.getBaseColorTextureInfo()],
      ['emissive', m.getEmissiveTexture(), m.getEmissiveTextureInfo()],
      ['normal', m.getNormalTexture(), m.getNormalTextureInfo()],
      ['occlusion', m.getOcclusionTexture(), m.getOcclusionTextureInfo()],
      ['metallicRoughness', m.getMetallicRoughnessTexture(), m.getMetallicRoughnessTextureInfo()],
    ];
    for (const [slot, tex, info] of slots) {
      if (!tex) continue;
      if (info && info.getTexCoord() !== 0) { dropped.add(`${where}: ${slot} texture reads TEXCOORD_${info.getTexCoord()} (only TEXCOORD_0 is kept): dropped`); continue; }
      const t = copyTexture(tex, `${where}: ${slot} texture`);
      if (!t) continue;
      setTexture(c, slot, t);
      const outInfo = textureInfo(c, slot);
      if (info && outInfo) {
        outInfo.setWrapS(info.getWrapS()).setWrapT(info.getWrapT()).setMagFilter(info.getMagFilter()).setMinFilter(info.getMinFilter());
        if (info.listExtensions().length) dropped.add(`${where}: ${slot} texture extensions (${info.listExtensions().map((e) => e.extensionName).join(', ')}): dropped`);
      }
    }
    const ext = m.listExtensions().map((e) => e.extensionName);
    if (ext.length) dropped.add(`${where}: material extensions ${ext.join(', ')}: dropped (core PBR kept)`);
    materials.set(index, c);
  }
  return { materials, dropped: [...dropped] };
}

function setTexture(m: Material, slot: Slot, t: Texture): void {
  switch (slot) {
    case 'baseColor': m.setBaseColorTexture(t); break;
    case 'emissive': m.setEmissiveTexture(t); break;
    case 'normal': m.setNormalTexture(t); break;
    case 'occlusion': m.setOcclusionTexture(t); break;
    case 'metallicRoughness': m.setMetallicRoughnessTexture(t); break;
  }
}

function textureInfo(m: Material, slot: Slot): TextureInfo | null {
  switch (slot) {
    case 'baseColor': return m.getBaseColorTextureInfo();
    case 'emissive': return m.getEmissiveTextureInfo();
    case 'normal': return m.getNormalTextureInfo();
    case 'occlusion': return m.getOcclusionTextureInfo();
    case 'metallicRoughness': return m.getMetallicRoughnessTextureInfo();
  }
}
