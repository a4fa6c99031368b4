// Page self-check, read by tests/test_report_page.py: once loaded, <html data-check> reads
// "images-ok:N/M errors:K" (M images, N of them decoded; K script or resource errors).
(function () {
  "use strict";
  var errors = [];
  window.addEventListener("error", function (e) {
    var t = e.target;
    errors.push(t && t !== window && t.tagName ? "cannot load " + t.tagName : String(e.message));
  }, true);
  window.addEventListener("load", function () {
    var imgs = document.images, ok = 0;
    for (var i = 0; i < imgs.length; i++) {
      if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
    }
    var root = document.documentElement;
    root.setAttribute("data-check", "images-ok:" + ok + "/" + imgs.length + " errors:" + errors.length);
    if (errors.length) root.setAttribute("data-errors", errors.join("; "));
  });
})();
