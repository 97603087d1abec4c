"""``omniplan serve``: the plan editor in the browser, its JSON API and the self-contained HTML report.

:mod:`planner.serve.view` turns a plan into the JSON the page draws, :mod:`planner.serve.report` writes
``omniplan solve --html``, :mod:`planner.serve.app` is the ASGI application (Starlette) and
:mod:`planner.serve.live` the warm re-planner behind the page's live drags.
"""
