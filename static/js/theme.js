// The page's theme, set before it paints (a classic script in <head>): light, dark,
// or high contrast for sunlight; "auto" follows the browser's prefers-color-scheme.
// The choice is remembered in this browser. Modules hear of changes ("ocs:theme").
(function () {
  const KEY = "ocs-theme";
  const THEMES = ["auto", "light", "dark", "contrast"];
  const dark = window.matchMedia("(prefers-color-scheme: dark)");
  function chosen() {
    try {
      const value = localStorage.getItem(KEY);
      return THEMES.includes(value) ? value : "auto";
    } catch {
      return "auto";  // (storage refused: the browser's choice)
    }
  }
  function apply() {
    const choice = chosen();
    const theme = choice === "auto" ? (dark.matches ? "dark" : "light") : choice;
    document.documentElement.dataset.theme = theme;
    document.dispatchEvent(new CustomEvent("ocs:theme", { detail: theme }));
  }
  apply();
  dark.addEventListener("change", apply);
  window.ocsTheme = {
    THEMES,
    chosen,
    set(value) {
      try {
        localStorage.setItem(KEY, value);
      } catch {
        // not remembered, but applied
      }
      apply();
    },
  };
})();
