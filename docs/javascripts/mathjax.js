// MathJax 3 for the site's equations: pymdownx.arithmatex (generic mode: \( \) inline, \[ \]
// display, in elements of class "arithmatex") and the notebooks' Markdown cells, rendered by
// mkdocs-jupyter, which keep Jupyter's $ $ and $$ $$. Nothing else on a page is typeset.
window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"], ["$", "$"]],
    displayMath: [["\\[", "\\]"], ["$$", "$$"]],
    processEscapes: true,
    processEnvironments: true,
  },
  options: {
    ignoreHtmlClass: ".*|",
    processHtmlClass: "arithmatex|jp-MarkdownOutput",
  },
};

document$.subscribe(() => {
  MathJax.startup.output.clearCache();
  MathJax.typesetClear();
  MathJax.texReset();
  MathJax.typesetPromise();
});
