abical_result: 1
parameters: {}
