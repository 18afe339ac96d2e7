"""Controller design on the twin: the tunings of the twin's controllers (:mod:`twin.design.tuning`), the
twin's own linear model for the LQG (:mod:`twin.design.lqg_plant`), the LP that trains the shaped DOBC's
cancellation filter (:mod:`twin.design.shaping`) and its filter files (:mod:`twin.design.filters`).

Builds on the twin (:mod:`twin`) and the controllers (:mod:`controllers`); the studies build on it.
"""
