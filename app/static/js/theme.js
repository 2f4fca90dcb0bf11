// The page's theme, set before it paints (a classic script in <head>): light, dark,
// or high contrast for sunlight; "auto" follows the browser: prefers-contrast: more
// gives high contrast, else prefers-color-scheme light or dark.
// The choice is remembered in this browser. Modules hear of changes ("ocs:theme").
(function () {
  const KEY = "ocs-theme";
  const THEMES = ["auto", "light", "dark", "contrast"];
  const dark = window.matchMedia("(prefers-color-scheme: dark)");
  const more = window.matchMedia("(prefers-contrast: more)");
  let kept = null;  // the choice when the browser refuses storage: this page keeps it
  function chosen() {
    try {
      const value = localStorage.getItem(KEY);
      if (value !== null && THEMES.includes(value)) return value;
    } catch {
      // storage refused: what this page was told, else the browser's choice
    }
    return kept || "auto";
  }
  function apply() {
    const choice = chosen();
    const browser = more.matches ? "contrast" : dark.matches ? "dark" : "light";
    const theme = choice === "auto" ? browser : choice;
    document.documentElement.dataset.theme = theme;
    document.dispatchEvent(new CustomEvent("ocs:theme", { detail: theme }));
  }
  apply();
  for (const query of [dark, more]) {
    if (query.addEventListener) query.addEventListener("change", apply);
    else if (query.addListener) query.addListener(apply);  // (Safari before 14)
  }
  window.ocsTheme = {
    THEMES,
    chosen,
    set(value) {
      kept = THEMES.includes(value) ? value : "auto";
      try {
        localStorage.setItem(KEY, kept);
      } catch {
        // not remembered across visits, but applied and kept on this page
      }
      apply();
    },
  };
})();
