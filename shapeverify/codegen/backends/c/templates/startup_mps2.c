/*
 * Minimal start-up for QEMU's mps2-an386 (Cortex-M4F): vector table, .data/.bss
 * initialisation, FPU enable, and ARM semihosting for output and exit.
 * Part of the shapeverify test harness; not needed by the controller library.
 */
extern unsigned long _estack, _sidata, _sdata, _edata, _sbss, _ebss;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
void sv_write(const char *s);
void sv_exit(int code);

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void sv_write(const char *s)
{
    (void)semihost(0x04, s); /* SYS_WRITE0 */
}

void sv_exit(int code)
{
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (0x20026) or RunTimeErrorUnknown (0x20023) */
    (void)semihost(0x18, (const void *)(code == 0 ? 0x20026ul : 0x20023ul));
    for (;;) {
    }
}

void Fault_Handler(void)
{
    sv_write("fault\n");
    sv_exit(1);
}

void Reset_Handler(void)
{
    unsigned long *src = &_sidata;
    unsigned long *dst = &_sdata;
    volatile unsigned long *cpacr = (volatile unsigned long *)0xE000ED88ul;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0ul;
    }
    *cpacr |= 0xFul << 20; /* CP10, CP11: full access to the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    sv_exit(main());
}

struct vector_table {
    const void *initial_sp;
    void (*handlers[15])(void);
};

__attribute__((section(".isr_vector"), used)) static const struct vector_table vectors = {
    &_estack,
    {Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, 0,
     0, 0, 0, Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler},
};
