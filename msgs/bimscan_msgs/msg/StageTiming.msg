# Wall-clock time of one processing stage.

string stage
float64 seconds
