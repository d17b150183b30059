/*
 * FMI 2.0 platform types (default platform), written for quadform from the type definitions
 * of the FMI 2.0 standard (section 2.1.2 "Platform Dependent Definitions").
 */
#ifndef fmi2TypesPlatform_h
#define fmi2TypesPlatform_h

/* Name of this platform type set, returned by fmi2GetTypesPlatform. */
#define fmi2TypesPlatform "default"

/* Opaque handles. */
typedef void *fmi2Component;            /* an instance of an FMU */
typedef void *fmi2ComponentEnvironment; /* the importer's pointer, passed back to callbacks */
typedef void *fmi2FMUstate;             /* a saved internal state of an FMU instance */
typedef unsigned int fmi2ValueReference;

/* Variable types. */
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

/* Values of fmi2Boolean. */
#define fmi2True 1
#define fmi2False 0

#endif /* fmi2TypesPlatform_h */
