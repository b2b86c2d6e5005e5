"""Tools for working on uuvlab itself (not used by the library or the dashboard at run time).

* ``browser``: the dashboard under ``streamlit run`` driven by headless Chromium
  (the browser test, the README screenshots, the browser benchmark).
"""
