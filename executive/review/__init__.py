"""Reading a flight: diagrams of trees, the timeline of a log, the HTML report, the live terminal view."""
