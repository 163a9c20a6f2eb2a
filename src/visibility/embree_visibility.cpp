#include "visibility/visibility.h"
// Implementation in progress (issue 2, visibility).
