// "Connect a phone": the dashboard's links on this network, with a QR code of each
// (rendered by the server, GET /connect/{i}/qr.svg), in a dialog.
import { $, API, api, guarded } from "./api.js";

async function openConnect() {
  let c;
  try {
    c = await api("GET", "/connect");
  } catch (/** @type {any} */ err) {  // (offline, or the token is missing): said in the dialog
    $("connect-note").textContent = `the links cannot be shown: ${err.message}`;
    $("connect-links").replaceChildren();
    $("connect", HTMLDialogElement).showModal();
    return;
  }
  $("connect-note").textContent = c.note;
  const list = $("connect-links");
  list.replaceChildren();
  c.links.forEach((link, i) => {
    const li = document.createElement("li");
    const a = Object.assign(document.createElement("a"), { href: link.url, textContent: link.url });
    const img = Object.assign(document.createElement("img"), {
      src: `${API}/connect/${i}/qr.svg`, alt: `QR code of ${link.url}`, width: 256, height: 256,
    });
    li.append(img, a);
    list.append(li);
  });
  $("connect", HTMLDialogElement).showModal();
}

export function initConnect() {
  $("connect-open").addEventListener("click", (e) => guarded(e.target, null, openConnect));
  $("connect-close").addEventListener("click", () => $("connect", HTMLDialogElement).close());
}
