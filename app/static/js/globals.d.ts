// What the dashboard's modules find on the page beside them (make lint's tsc reads it).

/** uPlot 1.6 (vendor/uplot, a classic script): its own types are not vendored. */
declare const uPlot: any;

interface Window {
  /** theme.js's choice of theme (absent when it did not run). */
  ocsTheme?: { THEMES: string[]; chosen(): string; set(value: string): void };
}
