/**
 * The map view's transform between the map frame (metres, y up) and the screen (CSS
 * pixels, y down): a scale and the map point at the view's centre.
 */

export interface View {
  /** Screen pixels per metre. */
  scale: number;
  /** The map point at the centre of the view, m. */
  centreX_m: number;
  centreY_m: number;
  /** The view's size, CSS pixels. */
  width: number;
  height: number;
}

export interface Extent {
  minX_m: number;
  minY_m: number;
  maxX_m: number;
  maxY_m: number;
}

export const SCALE_MIN = 2;
export const SCALE_MAX = 2000;

export function toScreen(view: View, x_m: number, y_m: number): [number, number] {
  return [
    view.width / 2 + (x_m - view.centreX_m) * view.scale,
    view.height / 2 - (y_m - view.centreY_m) * view.scale,
  ];
}

export function toMap(view: View, x_px: number, y_px: number): [number, number] {
  return [
    view.centreX_m + (x_px - view.width / 2) / view.scale,
    view.centreY_m - (y_px - view.height / 2) / view.scale,
  ];
}

/** Zoom by `factor` keeping the map point under (x_px, y_px) where it is. */
export function zoomAt(view: View, factor: number, x_px: number, y_px: number): View {
  const scale = Math.min(SCALE_MAX, Math.max(SCALE_MIN, view.scale * factor));
  const [x_m, y_m] = toMap(view, x_px, y_px);
  return {
    ...view,
    scale,
    centreX_m: x_m - (x_px - view.width / 2) / scale,
    centreY_m: y_m + (y_px - view.height / 2) / scale,
  };
}

/** Move the map by (dx, dy) screen pixels (a drag). */
export function panBy(view: View, dx_px: number, dy_px: number): View {
  return { ...view, centreX_m: view.centreX_m - dx_px / view.scale, centreY_m: view.centreY_m + dy_px / view.scale };
}

/** The view showing all of `extent` with a margin. */
export function fitTo(view: View, extent: Extent, margin_px = 24): View {
  const w = Math.max(1e-6, extent.maxX_m - extent.minX_m);
  const h = Math.max(1e-6, extent.maxY_m - extent.minY_m);
  const scale = Math.min(
    SCALE_MAX,
    Math.max(SCALE_MIN, Math.min((view.width - 2 * margin_px) / w, (view.height - 2 * margin_px) / h)),
  );
  return {
    ...view,
    scale,
    centreX_m: (extent.minX_m + extent.maxX_m) / 2,
    centreY_m: (extent.minY_m + extent.maxY_m) / 2,
  };
}

/** A scale bar of a round length (1, 2 or 5 × 10ⁿ m) at most `max_px` long. */
export function scaleBar(view: View, max_px = 120): { metres: number; px: number; label: string } {
  const most = max_px / view.scale;
  const power = 10 ** Math.floor(Math.log10(most));
  const metres = [5, 2, 1].map((k) => k * power).find((m) => m <= most) ?? power;
  const label = metres >= 1 ? `${metres} m` : `${Math.round(metres * 100)} cm`;
  return { metres, px: metres * view.scale, label };
}
