// lightgap report: wipe, flicker, exposure, zoom and parameter sliders. Plain JS, no network.
(function () {
  "use strict";

  // -- page-wide exposure: an SVG filter that decodes sRGB (γ 2.2), scales by 2^EV, re-encodes
  function setExposure(ev) {
    var gain = Math.pow(2, ev);
    document.querySelectorAll("#ev-scale feFuncR, #ev-scale feFuncG, #ev-scale feFuncB").forEach(function (f) {
      f.setAttribute("slope", String(gain));
    });
    document.body.classList.toggle("ev-on", ev !== 0);
    var out = document.getElementById("ev-value");
    if (out) { out.textContent = (ev > 0 ? "+" : "") + ev.toFixed(1) + " EV"; }
  }
  var ev = document.getElementById("ev");
  if (ev) {
    ev.addEventListener("input", function () { setExposure(parseFloat(ev.value)); });
    setExposure(parseFloat(ev.value));
  }

  // -- wipe and flicker between two panels of a figure
  document.querySelectorAll(".cmp").forEach(function (cmp) {
    var a = cmp.querySelector(".cmp-a"), b = cmp.querySelector(".cmp-b");
    var selA = cmp.querySelector(".sel-a"), selB = cmp.querySelector(".sel-b");
    var wipe = cmp.querySelector(".wipe"), flick = cmp.querySelector(".flicker");
    var line = cmp.querySelector(".wipe-line");
    function update() {
      a.src = selA.value; b.src = selB.value;
      var x = parseFloat(wipe.value);
      b.style.clipPath = "inset(0 0 0 " + x + "%)";
      line.style.left = x + "%";
    }
    selA.addEventListener("change", update);
    selB.addEventListener("change", update);
    wipe.addEventListener("input", update);
    function hold(on) {
      // press and hold shows image B over all of A; release returns to the wipe
      b.style.clipPath = on ? "inset(0 0 0 0)" : "inset(0 0 0 " + wipe.value + "%)";
      flick.classList.toggle("held", on);
    }
    flick.addEventListener("mousedown", function (e) { e.preventDefault(); hold(true); });
    flick.addEventListener("touchstart", function (e) { e.preventDefault(); hold(true); });
    ["mouseup", "mouseleave", "touchend"].forEach(function (n) { flick.addEventListener(n, function () { hold(false); }); });
    update();
  });

  // -- parameter sliders: swap every row's image for the precomputed value
  document.querySelectorAll(".param").forEach(function (box) {
    var input = box.querySelector("input"), value = box.querySelector(".param-value");
    var values = JSON.parse(box.dataset.values);
    function update() {
      var i = parseInt(input.value, 10);
      value.textContent = values[i];
      box.querySelectorAll("img[data-srcs]").forEach(function (img) {
        img.src = JSON.parse(img.dataset.srcs)[i];
      });
    }
    input.addEventListener("input", update);
    update();
  });

  // -- click to enlarge by a whole factor, nearest neighbour: pixels stay honest
  var box = document.getElementById("zoom"), big = document.getElementById("zoom-img");
  document.querySelectorAll("img.render, img.plot").forEach(function (img) {
    img.addEventListener("click", function () {
      var w = img.naturalWidth, h = img.naturalHeight;
      var scale = img.classList.contains("plot") ? Math.min(1, (innerWidth - 40) / w)
                : Math.max(1, Math.floor(Math.min((innerWidth - 40) / w, (innerHeight - 60) / h)));
      big.src = img.src;
      big.style.width = (w * scale) + "px";
      big.className = img.classList.contains("plot") ? "plot" : "render";
      document.getElementById("zoom-caption").textContent = (img.alt || "") + (scale > 1 ? "  (×" + scale + ")" : "");
      box.hidden = false;
    });
  });
  if (box) { box.addEventListener("click", function () { box.hidden = true; }); }
})();

// a formula is a picture: a click copies its TeX source (also shown as text under it)
document.querySelectorAll(".formula").forEach((box) => {
  box.addEventListener("click", () => {
    const svg = box.querySelector("svg[data-tex]");
    if (!svg) return;
    const tex = svg.getAttribute("data-tex");
    const done = () => { box.classList.add("copied"); setTimeout(() => box.classList.remove("copied"), 1200); };
    if (navigator.clipboard && navigator.clipboard.writeText) navigator.clipboard.writeText(tex).then(done, done);
    else done();
  });
});
