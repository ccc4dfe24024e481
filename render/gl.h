#pragma once
// OpenGL 4.5 core declarations, resolved against libOSMesa (which exports
// every non-DSA entry point); render/ .cc files include this, never <GL/gl.h>.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
