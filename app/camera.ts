/**
 * The default view (issue 11): the character from the front-left, a little
 * above the shoulders, far enough to hold the objects on both sides. The
 * objects stand beside the character (objects.ts), so from here a reaching arm
 * runs across the screen and its stretch reads as length, where the old view
 * (objects in front, camera in front) foreshortened it: a 1.8x forearm looked
 * like an ordinary reach. Sized by the character's height only, so any model
 * scale frames alike.
 *
 * World space, model units; the character faces +Z, its left is +X.
 */
export interface View {
  position: [number, number, number];
  target: [number, number, number];
}

/** Azimuth of the camera from the character's front, toward its left (+X), radians. */
export const VIEW_AZIMUTH = (18 * Math.PI) / 180;
/** Camera distance from the target, character heights. */
export const VIEW_DISTANCE = 2.7;

export function defaultView(height: number, groundY: number, cx: number, cz: number): View {
  const h = height > 0 ? height : 1;
  // Target a little to the character's left (screen right) so that the panel on the
  // right of the page does not hide the objects on that side.
  const target: [number, number, number] = [cx + 0.12 * h, groundY + 0.66 * h, cz + 0.15 * h];
  const d = VIEW_DISTANCE * h, up = 0.22; // elevation, radians: looks slightly down on the arms
  const position: [number, number, number] = [
    target[0] + d * Math.cos(up) * Math.sin(VIEW_AZIMUTH),
    target[1] + d * Math.sin(up),
    target[2] + d * Math.cos(up) * Math.cos(VIEW_AZIMUTH),
  ];
  return { position, target };
}
