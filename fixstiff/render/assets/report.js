// Moves the part of the 3-D view (trace 0 of #view) by the rigid-body motion the
// select names, scaled by the amplitude slider: p + a g (v + omega x (p - o)).
// FIXSTIFF = {vertices [mm], origin [mm], motions: [{name, twist [m, rad], gain, umax [m], load}]}
(function () {
  const gd = document.getElementById("view");
  const sel = document.getElementById("shape");
  const amp = document.getElementById("amp");
  const btn = document.getElementById("play");
  const factor = document.getElementById("factor");
  const V = FIXSTIFF.vertices;
  const o = FIXSTIFF.origin;

  function field(m) { // displacement per unit twist at each vertex [mm]
    const t = m.twist;
    return V.map(function (p) {
      const r = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
      return [
        1e3 * t[0] + t[4] * r[2] - t[5] * r[1],
        1e3 * t[1] + t[5] * r[0] - t[3] * r[2],
        1e3 * t[2] + t[3] * r[1] - t[4] * r[0],
      ];
    });
  }

  let current = null;
  let u = null;
  function draw() {
    const m = FIXSTIFF.motions[+sel.value];
    if (!m) return;
    if (current !== m) {
      current = m;
      u = field(m);
      factor.textContent = m.load
        ? "displacement magnified x" + m.gain.toPrecision(3) + ", max |u| = " +
          (m.umax * 1e6).toPrecision(3) + " µm"
        : "mode shape, arbitrary amplitude (colour: relative |u|)";
    }
    const g = +amp.value * m.gain;
    const scale = m.load ? 1e3 : 1 / (m.umax * 1e3); // mm -> µm, or relative
    const x = [], y = [], z = [], c = [];
    for (let n = 0; n < V.length; n++) {
      x.push(V[n][0] + g * u[n][0]);
      y.push(V[n][1] + g * u[n][1]);
      z.push(V[n][2] + g * u[n][2]);
      c.push(Math.hypot(u[n][0], u[n][1], u[n][2]) * scale);
    }
    Plotly.restyle(gd, {
      x: [x], y: [y], z: [z], intensity: [c],
      cmax: [m.load ? m.umax * 1e6 : 1],
      "colorbar.title.text": [m.load ? "|u| [µm]" : "|u| (relative)"],
    }, [0]);
  }

  let timer = null;
  let phase = Math.PI / 2;
  btn.addEventListener("click", function () {
    if (timer) {
      clearInterval(timer);
      timer = null;
      btn.textContent = "play";
      return;
    }
    btn.textContent = "stop";
    timer = setInterval(function () {
      phase += 0.15;
      amp.value = Math.sin(phase).toFixed(2);
      draw();
    }, 60);
  });
  sel.addEventListener("change", draw);
  amp.addEventListener("input", draw);
  draw();
})();
