#pragma once
// The gnuplot escapers (GnuplotString, GnuplotCommentText) are in escape.h, with
// the escapers of every other output language; this header forwards to it.
#include "app/report/escape.h"
