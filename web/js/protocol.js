// The WebSocket protocol of docs/interfaces.md: text messages as JSON, each phone frame as one
// binary message (a 4-byte big-endian header length, the UTF-8 JSON header, the JPEG bytes).

/** One binary frame message from a JPEG and its header fields ({t, gravity?, attitude?, steps?}). */
export function encodeFrame(header, jpegBytes) {
  const head = new TextEncoder().encode(JSON.stringify(header));
  const jpeg = new Uint8Array(jpegBytes);
  const out = new Uint8Array(4 + head.length + jpeg.length);
  new DataView(out.buffer).setUint32(0, head.length, false);
  out.set(head, 4);
  out.set(jpeg, 4 + head.length);
  return out.buffer;
}

/** The WebSocket URL of this page's camnavd (wss: when the page came over https:). */
export function sessionUrl(location) {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  return scheme + "//" + location.host + "/api/v1/ws";
}

/**
 * A navigation session over one WebSocket. `handlers` get `welcome`, `update`, `error` and
 * `closed` (with a reason a person can read).
 */
export class NavSocket {
  constructor(url, handlers) {
    this.handlers = handlers;
    this.ws = new WebSocket(url);
    this.ws.binaryType = "arraybuffer";
    this.ws.onmessage = (ev) => this.onMessage(ev);
    this.ws.onclose = (ev) => this.handlers.closed?.(closeReason(ev));
    this.opened = new Promise((resolve, reject) => {
      this.ws.onopen = () => resolve();
      this.ws.onerror = () => reject(new Error("could not connect to " + url));
    });
  }

  onMessage(ev) {
    if (typeof ev.data !== "string") return;
    let msg;
    try {
      msg = JSON.parse(ev.data);
    } catch {
      return;
    }
    const handler = this.handlers[msg.type];
    if (handler) handler(msg);
  }

  get isOpen() {
    return this.ws.readyState === WebSocket.OPEN;
  }

  /** Bytes still waiting in the browser's send buffer. */
  get buffered() {
    return this.ws.bufferedAmount;
  }

  hello(intrinsics, to) {
    this.ws.send(JSON.stringify({ type: "hello", intrinsics, to }));
  }

  setDestination(to) {
    this.ws.send(JSON.stringify({ type: "to", to }));
  }

  sendFrame(header, jpegBytes) {
    this.ws.send(encodeFrame(header, jpegBytes));
  }

  close() {
    if (this.ws.readyState <= WebSocket.OPEN) this.ws.close(1000, "stopped");
  }
}

function closeReason(ev) {
  if (ev.code === 1000) return "Navigation stopped.";
  if (ev.code === 1001) return "The server is restarting. Try again in a moment.";
  if (ev.code === 1009) return "A camera frame was too large for the server.";
  if (ev.code === 1008) return "The server closed the session: " + (ev.reason || "bad messages");
  return "The connection was lost" + (ev.reason ? ": " + ev.reason : ".");
}
