# The state of one action, as the state machine reports it to the planner.
uint8 EXECUTING=0
uint8 DONE=1
uint8 FAILED=2
uint8 PENDING=3

string id                         # the action command's id
string caption
uint8 status                      # EXECUTING, DONE, FAILED or PENDING
uint32 elapsed_frames             # frames since the action started executing
float32 elapsed_s
string reason                     # why it failed, empty otherwise
