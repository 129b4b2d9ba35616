// Mouse orbit (drag: azimuth and elevation) and zoom (wheel) of a viewer's camera.
export function attachOrbit(canvas, viewer) {
  let drag = null;
  canvas.onpointerdown = (e) => {
    drag = { x: e.clientX, y: e.clientY, azimuth: viewer.settings.azimuth, elevation: viewer.settings.elevation };
    canvas.setPointerCapture(e.pointerId);
  };
  canvas.onpointermove = (e) => {
    if (!drag) return;
    const azimuth = drag.azimuth - 0.4 * (e.clientX - drag.x);
    const elevation = Math.max(-89.9, Math.min(89.9, drag.elevation + 0.4 * (e.clientY - drag.y)));
    viewer.setView({ azimuth, elevation });
  };
  canvas.onpointerup = () => {
    drag = null;
  };
  canvas.onwheel = (e) => {
    e.preventDefault();
    viewer.setView({ zoom: viewer.settings.zoom * 1.1 ** (-e.deltaY / 100) });
  };
}
