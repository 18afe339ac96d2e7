"""The studies behind the scenarios: one module per scenario, named as the scenario (``scenarios/NAME.py``
runs :mod:`twin.studies.NAME`).

A study takes quantities (a model, a disturbance, SI options), returns a result object, and ends with the
functions that write, print and draw it; the scenario script parses the command line and calls them.
"""
