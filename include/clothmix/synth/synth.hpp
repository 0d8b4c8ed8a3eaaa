#pragma once
// Everything of the synth module (METHOD.md §4): decomposition of motions, selection, edits,
// reconstruction, the interactive Mixer, designer motions and report measures.
#include "clothmix/synth/decompose.hpp"
#include "clothmix/synth/edit.hpp"
#include "clothmix/synth/generate.hpp"
#include "clothmix/synth/measures.hpp"
#include "clothmix/synth/mixer.hpp"
#include "clothmix/synth/reconstruct.hpp"
#include "clothmix/synth/selection.hpp"
