// The floorplan on a canvas: the floor's image (or its walls), its areas, the route, the
// destination and the user's position, heading and uncertainty. Floor frame: metres, x east,
// y north (up on the plan); headings are degrees counter-clockwise from +x.

const COLORS = {
  background: "#f4f6f8",
  wall: "#3b4450",
  area: "rgba(22, 50, 92, 0.06)",
  areaEdge: "rgba(22, 50, 92, 0.35)",
  here: "rgba(255, 196, 0, 0.22)",
  route: "#0b63ce",
  destination: "#c2185b",
  user: "#0b63ce",
  uncertainty: "rgba(11, 99, 206, 0.18)",
  stale: "#6b7480",
};

export class Floorplan {
  constructor(canvas, building) {
    this.canvas = canvas;
    this.building = building;
    this.floorId = building.floors[0]?.id;
    this.images = new Map();
    this.state = null;
    this.destination = null;
    window.addEventListener("resize", () => this.draw());
  }

  /** Loads each floor's plan image (floors without one are drawn from their walls). */
  async loadImages() {
    await Promise.all(
      this.building.floors
        .filter((f) => f.image)
        .map(
          (f) =>
            new Promise((resolve) => {
              const img = new Image();
              img.onload = () => {
                this.images.set(f.id, img);
                resolve();
              };
              img.onerror = () => resolve();
              img.alt = "";
              img.src = "/api/v1/floors/" + encodeURIComponent(f.id) + "/image";
            }),
        ),
    );
    this.draw();
  }

  floor() {
    return this.building.floors.find((f) => f.id === this.floorId);
  }

  /** The floor's extent in metres: from its image when it has one, else its walls and areas. */
  extent(floor) {
    const img = this.images.get(floor.id);
    if (img && floor.image) {
      const s = floor.image.px_per_m;
      const [ox, oy] = floor.image.origin_px;
      return { x0: -ox / s, x1: (img.naturalWidth - ox) / s, y0: (oy - img.naturalHeight) / s, y1: oy / s };
    }
    const pts = [];
    for (const w of this.building.walls.filter((w) => w.floor === floor.id)) pts.push(...w.polyline);
    for (const a of this.building.areas.filter((a) => a.floor === floor.id)) pts.push(...a.polygon);
    if (pts.length === 0) return { x0: 0, x1: 10, y0: 0, y1: 10 };
    const xs = pts.map((p) => p[0]);
    const ys = pts.map((p) => p[1]);
    const pad = 1;
    return { x0: Math.min(...xs) - pad, x1: Math.max(...xs) + pad, y0: Math.min(...ys) - pad, y1: Math.max(...ys) + pad };
  }

  /** Shows a session update (position, heading, sigma, route, area) and the destination. */
  show(update, destination) {
    this.state = update;
    this.destination = destination;
    if (update && update.floor) this.floorId = update.floor;
    this.draw();
  }

  draw() {
    const floor = this.floor();
    if (!floor) return;
    const canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const cssW = canvas.clientWidth || 320;
    const cssH = canvas.clientHeight || 240;
    if (canvas.width !== Math.round(cssW * dpr) || canvas.height !== Math.round(cssH * dpr)) {
      canvas.width = Math.round(cssW * dpr);
      canvas.height = Math.round(cssH * dpr);
    }
    const ctx = canvas.getContext("2d");
    const e = this.extent(floor);
    const scale = Math.min(canvas.width / (e.x1 - e.x0), canvas.height / (e.y1 - e.y0));
    const offX = (canvas.width - (e.x1 - e.x0) * scale) / 2;
    const offY = (canvas.height - (e.y1 - e.y0) * scale) / 2;
    const px = (p) => [offX + (p[0] - e.x0) * scale, offY + (e.y1 - p[1]) * scale];

    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = COLORS.background;
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const img = this.images.get(floor.id);
    if (img) {
      const [x, y] = px([e.x0, e.y1]);
      ctx.drawImage(img, x, y, (e.x1 - e.x0) * scale, (e.y1 - e.y0) * scale);
    }
    const here = this.state && this.state.area;
    for (const a of this.building.areas.filter((a) => a.floor === floor.id)) {
      path(ctx, a.polygon.map(px), true);
      ctx.fillStyle = a.id === here ? COLORS.here : COLORS.area;
      ctx.fill();
      ctx.strokeStyle = COLORS.areaEdge;
      ctx.lineWidth = 1 * dpr;
      ctx.stroke();
    }
    if (!img) {
      ctx.strokeStyle = COLORS.wall;
      ctx.lineWidth = 2 * dpr;
      for (const w of this.building.walls.filter((w) => w.floor === floor.id)) {
        path(ctx, w.polyline.map(px), false);
        ctx.stroke();
      }
    }
    const s = this.state;
    if (s && s.route && s.route.length > 1) {
      path(ctx, s.route.map(px), false);
      ctx.strokeStyle = COLORS.route;
      ctx.lineWidth = 5 * dpr;
      ctx.lineJoin = "round";
      ctx.lineCap = "round";
      ctx.stroke();
    }
    if (this.destination && this.destination.floor === floor.id) {
      const [x, y] = px(this.destination.position);
      ctx.fillStyle = COLORS.destination;
      ctx.beginPath();
      ctx.arc(x, y, 7 * dpr, 0, 2 * Math.PI);
      ctx.fill();
    }
    if (s && s.position && s.floor === floor.id) {
      const [x, y] = px(s.position);
      const sigma = Math.max(0.3, s.position_sigma_m || 0) * scale;
      ctx.fillStyle = COLORS.uncertainty;
      ctx.beginPath();
      ctx.arc(x, y, sigma, 0, 2 * Math.PI);
      ctx.fill();
      const color = s.state === "lost" ? COLORS.stale : COLORS.user;
      if (s.heading_deg != null) {
        const a = (-s.heading_deg * Math.PI) / 180;
        ctx.fillStyle = color;
        ctx.beginPath();
        ctx.moveTo(x + Math.cos(a) * 22 * dpr, y + Math.sin(a) * 22 * dpr);
        ctx.lineTo(x + Math.cos(a + 2.5) * 9 * dpr, y + Math.sin(a + 2.5) * 9 * dpr);
        ctx.lineTo(x + Math.cos(a - 2.5) * 9 * dpr, y + Math.sin(a - 2.5) * 9 * dpr);
        ctx.closePath();
        ctx.fill();
      }
      ctx.fillStyle = color;
      ctx.strokeStyle = "#fff";
      ctx.lineWidth = 2 * dpr;
      ctx.beginPath();
      ctx.arc(x, y, 7 * dpr, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    }
    canvas.setAttribute("aria-label", describe(floor, this.building, s));
  }
}

function path(ctx, points, closed) {
  ctx.beginPath();
  points.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  if (closed) ctx.closePath();
}

function describe(floor, building, s) {
  let text = "Floor plan of " + floor.name;
  if (s && s.area_name) text += "; you are in " + s.area_name;
  if (s && s.route && s.route.length > 1) text += "; the route is drawn in blue";
  return text + ".";
}
